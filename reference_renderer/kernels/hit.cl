/* hit.cl — rays, hits, and the scene's buffers.
 * A primitive id is kind << 28 | index. A ray remembers the primitive it leaves from (`skip`), and each
 * shape uses that to drop the root at t = 0 exactly instead of with an epsilon: planar primitives cannot
 * hit themselves again, and a sphere's second root is known in closed form. That keeps rays robust whatever
 * the scene's scale. */
/* The kinds PRIM_SPHERE, PRIM_DISK, PRIM_RECT, PRIM_TRI, PRIM_SHIFT (= 28) and the record strides below come from
 * reference_renderer/layout.py (its prelude of #defines, the first piece of every program). */
#define PRIM_ID(kind, i) (((kind) << PRIM_SHIFT) | (i))
#define PRIM_KIND(id)    ((id) >> PRIM_SHIFT)
#define PRIM_INDEX(id)   ((id) & ((1 << PRIM_SHIFT) - 1))
#define NO_PRIM (-1)

typedef struct { real3 o, d; int skip; } Ray;   /* |d| = 1 */

typedef struct {
    real t;
    real3 p;       /* hit point */
    real3 n;       /* oriented unit normal: the side that emits */
    int prim, material, emitter;
} Hit;

/* Record layouts (reals per record; integers are stored as exact reals, < 2^24): SPHERE_STRIDE, DISK_STRIDE,
 * RECT_STRIDE, TRI_STRIDE, NODE_STRIDE, each with its fields in reference_renderer/layout.py. */

/* The record cache. A kind of record of which the scene has exactly one (a compile-time count of 1: N_SPHERES,
 * N_MATERIALS, ...) is copied once per work-item into the SceneData below, and its readers take a private pointer
 * to that copy (SphereRec, ..., MaterialRec), constant offsets into registers. In the lockstep step (render.cl)
 * nearly every load sits under a branch (a hit, a surviving path), and LLVM 14's loop vectoriser turns a load
 * under a branch into one scalar load per path with a branch each, even when every path loads the same address:
 * its cost model then keeps the whole step scalar. Kinds with several records stay in global memory. */
#ifndef N_MATERIALS   /* a program without a scene (the BRDF probe): no counts, nothing cached */
#define N_MATERIALS 0
#endif
#ifndef N_EMITTERS
#define N_EMITTERS 0
#endif
#if defined(N_SPHERES) && N_SPHERES == 1
#define CACHE_SPHERES
typedef const real* SphereRec;
#else
typedef __global const real* SphereRec;
#endif
#if defined(N_DISKS) && N_DISKS == 1
#define CACHE_DISKS
typedef const real* DiskRec;
#else
typedef __global const real* DiskRec;
#endif
#if defined(N_RECTS) && N_RECTS == 1
#define CACHE_RECTS
typedef const real* RectRec;
#else
typedef __global const real* RectRec;
#endif
#if defined(N_MATERIALS) && N_MATERIALS == 1
#define CACHE_MATERIALS
typedef const real* MaterialRec;
#else
typedef __global const real* MaterialRec;
#endif
#if defined(N_EMITTERS) && N_EMITTERS == 1
#define CACHE_EMITTERS
typedef const real* EmitterRec;
typedef const int* EmitterInfo;
#else
typedef __global const real* EmitterRec;
typedef __global const int* EmitterInfo;
#endif
#if defined(N_POINTS) && N_POINTS == 1
#define CACHE_POINTS
typedef const real* PointRec;
#else
typedef __global const real* PointRec;
#endif

typedef struct {
    __global const real* spheres; int n_spheres;
    __global const real* disks;   int n_disks;
    __global const real* rects;   int n_rects;
    __global const real* tris;    __global const int* tri_info;    /* (material, emitter) per triangle */
    __global const real* nodes;   __global const int* node_info;   /* (first child or first tri, tri count) */
    int n_nodes;
    __global const real* emitters; __global const int* emitter_info; int n_emitters;
    __global const real* emit_tris; __global const real* emit_cdf;
    __global const real* points;  int n_points;
    __global const real* materials;
    int env_emitter;       /* index of the environment among the emitters, or −1 */
    real env_pdf_select;   /* 1 / number of emitters NEE chooses among */
    real offset_rel;       /* relative origin offset for triangle meshes */
#ifdef CACHE_SPHERES       /* the record cache (above): the one record of each such kind */
    real sphere1[SPHERE_STRIDE];
#endif
#ifdef CACHE_DISKS
    real disk1[DISK_STRIDE];
#endif
#ifdef CACHE_RECTS
    real rect1[RECT_STRIDE];
#endif
#ifdef CACHE_MATERIALS
    real material1[MATERIAL_STRIDE];
#endif
#ifdef CACHE_EMITTERS
    real emitter1[EMITTER_STRIDE]; int emitter_info1[EMITTER_INFO];
#endif
#ifdef CACHE_POINTS
    real point1[6];
#endif
#ifdef SPECTRAL
    __global const real* spectra;   /* the scene's spectra (spectrum.cl) */
    __global const real* lambda_cdf; /* the wavelength pdf's CDF over 1-nm bins (spectrum.cl) */
    __global const real* cmf;       /* the film's matching functions (film.cl) */
    spec lambda;                    /* this path's four wavelengths, nm */
    spec lambda_w;                  /* their estimator weights 1 / (4 p(λ_j)) (film.cl) */
#endif
#ifdef TIME
    real time;             /* the path's time (time.cl) */
    __global const real* tdata; __global const int* tmap;   /* time records: motion.cl, time.cl */
#endif
} SceneData;

/* A colour value of a record (albedo, radiance, intensity): RGB, or in spectral mode the record's spectrum
 * (its offset in the first slot) at the path's wavelengths. */
#ifdef SPECTRAL
OVERLOAD spec load_spec(const SceneData* sc, __global const real* p) {
    return spectrum_eval4(sc->spectra, (int)p[0], sc->lambda);
}
OVERLOAD spec load_spec(const SceneData* sc, const real* p) {   /* a cached record (below) */
    return spectrum_eval4(sc->spectra, (int)p[0], sc->lambda);
}
#elif defined(GREY)
#define load_spec(sc, p) ((p)[0])   /* the record's three equal channels */
#else
#define load_spec(sc, p) load3(p)
#endif

/* The record of index i of each kind: the cached copy where the kind has one record (i is then 0), else the
 * global table's. */
#ifdef CACHE_SPHERES
#define SPHERE_REC(sc, i) ((SphereRec)(sc)->sphere1)
#else
#define SPHERE_REC(sc, i) ((sc)->spheres + SPHERE_STRIDE * (i))
#endif
#ifdef CACHE_DISKS
#define DISK_REC(sc, i) ((DiskRec)(sc)->disk1)
#else
#define DISK_REC(sc, i) ((sc)->disks + DISK_STRIDE * (i))
#endif
#ifdef CACHE_RECTS
#define RECT_REC(sc, i) ((RectRec)(sc)->rect1)
#else
#define RECT_REC(sc, i) ((sc)->rects + RECT_STRIDE * (i))
#endif
#ifdef CACHE_MATERIALS
#define MATERIAL_REC(sc, i) ((MaterialRec)(sc)->material1)
#else
#define MATERIAL_REC(sc, i) ((sc)->materials + MATERIAL_STRIDE * (i))
#endif
#ifdef CACHE_EMITTERS
#define EMITTER_REC(sc, i) ((EmitterRec)(sc)->emitter1)
#define EMITTER_INFO_OF(sc, i) ((EmitterInfo)(sc)->emitter_info1)
#else
#define EMITTER_REC(sc, i) ((sc)->emitters + EMITTER_STRIDE * (i))
#define EMITTER_INFO_OF(sc, i) ((sc)->emitter_info + EMITTER_INFO * (i))
#endif
#ifdef CACHE_POINTS
#define POINT_REC(sc, i) ((PointRec)(sc)->point1)
#else
#define POINT_REC(sc, i) ((sc)->points + 6 * (i))
#endif

/* Fill the record cache from the global tables (once per work-item, at the kernel's start). */
INLINE void record_cache_fill(SceneData* sc) {
#ifdef CACHE_SPHERES
    for (int k = 0; k < SPHERE_STRIDE; ++k) sc->sphere1[k] = sc->spheres[k];
#endif
#ifdef CACHE_DISKS
    for (int k = 0; k < DISK_STRIDE; ++k) sc->disk1[k] = sc->disks[k];
#endif
#ifdef CACHE_RECTS
    for (int k = 0; k < RECT_STRIDE; ++k) sc->rect1[k] = sc->rects[k];
#endif
#ifdef CACHE_MATERIALS
    for (int k = 0; k < MATERIAL_STRIDE; ++k) sc->material1[k] = sc->materials[k];
#endif
#ifdef CACHE_EMITTERS
    for (int k = 0; k < EMITTER_STRIDE; ++k) sc->emitter1[k] = sc->emitters[k];
    for (int k = 0; k < EMITTER_INFO; ++k) sc->emitter_info1[k] = sc->emitter_info[k];
#endif
#ifdef CACHE_POINTS
    for (int k = 0; k < 6; ++k) sc->point1[k] = sc->points[k];
#endif
}
