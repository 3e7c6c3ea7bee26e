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
INLINE spec load_spec(const SceneData* sc, __global const real* p) {
    return spectrum_eval4(sc->spectra, (int)p[0], sc->lambda);
}
#elif defined(GREY)
#define load_spec(sc, p) ((p)[0])   /* the record's three equal channels */
#else
#define load_spec(sc, p) load3(p)
#endif
