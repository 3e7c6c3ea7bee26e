/* render.cl — the kernel entry: work-items take blocks of a pixel's (or probe's) samples of the launch
 * [sample_begin, sample_begin + sample_count) in turn (below). Per block and channel a work-item keeps shifted
 * sums S1 = Σ(x − K), S2 = Σ(x − K)² about K = the block's first sample (0 if it is not finite), so that the
 * variance does not cancel catastrophically, the count of finite samples, and the NaN and Inf counts: such
 * samples are counted, never added or replaced. The host turns the sums into mean and M2 and merges blocks and
 * launches exactly (Chan, Golub & LeVeque 1979).
 *
 * It also counts the finite samples of the launch by binary order of magnitude, for the gate's tail diagnostic
 * (fredholm/tails.py): bin 0 holds the zeros, bin 1 + clamp(ilogb|x| + TAIL_OFFSET, 0, TAIL_BINS − 2) the rest,
 * where |x| is the largest magnitude over the first three channels (RGB or XYZ). Summed over the pixels (atomic
 * adds once per work-item), the histogram is the survival function of the sample magnitudes at the powers of two,
 * from which the tail index of the estimator follows. */

#define TAIL_BINS 128
#define LOCKSTEP_CHECK 16   /* vertices between the lockstep group's tests for work left */
#define TAIL_OFFSET 63

#ifdef SPECTRAL
#define NCH (3 + SPECTRAL_BINS)   /* XYZ and the bins (film.cl) */
#else
#define NCH 3                     /* RGB */
#endif
#ifdef GREY
#define NACC 1                    /* a grey scene: one channel carries R = G = B (real.cl) */
#else
#define NACC NCH
#endif

/* A sample's start: its sampler, its time and wavelengths (one per path), and its first ray — from the camera,
 * or the probe's ray or virtual vertex. */
INLINE void sample_start(SceneData* sc, __global const real* sensor, int pix, int width, int height, uint s,
                         uint seed, Sampler* rng, PathState* ps, bool* virt) {
    sampler_init(rng, (uint)pix, s, seed);
#ifdef TIME
    sc->time = shutter_time(sc->tdata, (uint)pix, s, seed);
#endif
    Ray ray; Hit start;
    start.prim = NO_PRIM; start.emitter = -1; start.material = 0; start.t = 0;
    *virt = false;
#ifdef SENSOR_PROBE
    __global const real* pr = sensor + PROBE_STRIDE * pix;
    if (pr[0] == 0) { ray.o = load3(pr + 1); ray.d = load3(pr + 4); ray.skip = NO_PRIM; }
    else {   /* irradiance: a virtual vertex on the primitive the probe sits on (kind pr[0] − 2), if any */
        *virt = true;
        start.n = load3(pr + 4);
        start.p = load3(pr + 1);
        start.prim = pr[0] >= 2 ? PRIM_ID((int)pr[0] - 2, (int)pr[7]) : NO_PRIM;
        ray.o = start.p; ray.d = start.n; ray.skip = start.prim;
    }
#else
    U4 uc = next4(rng);
    ray = camera_ray(sensor, pix % width, pix / width, width, height, v2(uc.a, uc.b));
#endif
#ifdef SPECTRAL
    U4 ul = next4(rng);   /* the hero wavelength (spectrum.cl) */
    sc->lambda = sample_wavelengths(sc->lambda_cdf, ul.a, &sc->lambda_w);
#endif
    path_start(ps, ray, *virt, start);
}

/* A finished sample into the shifted sums: branch-free, NaN and Inf are counted and left out of the sums. */
INLINE void sample_record(const SceneData* sc, spec L, bool virt, bool first,
                          acc_t* K, acc_t* S1, acc_t* S2, uint* n, uint* nn, uint* ni, uint* tail) {
#ifdef SENSOR_PROBE
    if (virt) L = mul(L, (real)PI);
#endif
#ifdef SPECTRAL
    real v[NCH];
    film_record(sc->cmf, L, sc->lambda, sc->lambda_w, v);
#elif defined(GREY)
    real v[1] = {L};
#else
    real v[3] = {L.x, L.y, L.z};
#endif
    for (int c = 0; c < NACC; ++c) {
        bool bn = isnan(v[c]), bi = isinf(v[c]), ok = !(bn || bi);
        nn[c] += bn; ni[c] += bi;
        if (first) K[c] = ok ? (acc_t)v[c] : 0;
        acc_t d = ok ? (acc_t)v[c] - K[c] : 0;
        S1[c] += d; S2[c] += d * d; n[c] += ok;
    }
    real mag = 0;
    bool fin = true;
    for (int c = 0; c < imin(NACC, 3); ++c) { fin = fin && !(isnan(v[c]) || isinf(v[c])); mag = fmax(mag, fabs(v[c])); }
    if (fin) tail[mag == 0 ? 0 : 1 + iclamp(exponent_of(mag) + TAIL_OFFSET, 0, TAIL_BINS - 2)] += 1;
}

/* Take the next block from the launch's counter: its index j, pixel, sample range [first, end), and fresh sums.
 * False when every block is taken. */
INLINE bool block_take(volatile __global uint* next_block, uint blocks, int npix, uint sample_begin,
                       uint sample_count, uint block_samples, uint* j, int* pix, uint* first, uint* end,
                       acc_t* K, acc_t* S1, acc_t* S2, uint* n, uint* nn, uint* ni) {
    uint b = atomic_inc(next_block);
    if (b >= blocks) return false;
    *j = b; *pix = (int)(b % (uint)npix);
    uint skip = (b / (uint)npix) * block_samples, left = sample_count - skip;
    *first = sample_begin + skip; *end = *first + (left < block_samples ? left : block_samples);
    for (int c = 0; c < NACC; ++c) { K[c] = 0; S1[c] = 0; S2[c] = 0; n[c] = 0; nn[c] = 0; ni[c] = 0; }
    return true;
}

/* A finished block's sums into its slot (grey: the one channel to all three). */
INLINE void block_write(uint j, const acc_t* K, const acc_t* S1, const acc_t* S2, const uint* n, const uint* nn,
                        const uint* ni, __global acc_t* out_shift, __global acc_t* out_s1, __global acc_t* out_s2,
                        __global uint* out_n, __global uint* out_nan, __global uint* out_inf) {
    for (int c = 0; c < NCH; ++c) {
        int a = imin(c, NACC - 1);
        out_shift[NCH * j + c] = K[a]; out_s1[NCH * j + c] = S1[a]; out_s2[NCH * j + c] = S2[a];
        out_n[NCH * j + c] = n[a]; out_nan[NCH * j + c] = nn[a]; out_inf[NCH * j + c] = ni[a];
    }
}

__kernel void render(
    __global const real* spheres, int n_spheres,
    __global const real* disks, int n_disks,
    __global const real* rects, int n_rects,
    __global const real* tris, __global const int* tri_info,
    __global const real* nodes, __global const int* node_info, int n_nodes,
    __global const real* emitters, __global const int* emitter_info, int n_emitters, int env_emitter,
    __global const real* emit_tris, __global const real* emit_cdf,
    __global const real* points, int n_points,
    __global const real* materials,
    __global const real* sensor, int width, int height,
    uint seed, uint sample_begin, uint sample_count, uint block_samples, volatile __global uint* next_block,
    int max_depth, int rr_start, real offset_rel,
    __global acc_t* out_shift, __global acc_t* out_s1, __global acc_t* out_s2,
    __global uint* out_n, __global uint* out_nan, __global uint* out_inf, __global uint* out_vertices,
    volatile __global uint* out_tail
#ifdef SPECTRAL
    , __global const real* spectra, __global const real* cmf, __global const real* lambda_cdf
#endif
#ifdef TIME
    , __global const real* tdata, __global const int* tmap   /* shutter and time records (time.cl) */
#endif
    )
{
    /* The launch's samples [sample_begin, sample_begin + sample_count) of every pixel are cut into blocks of
     * block_samples consecutive samples; block j is pixel j mod P (P = width · height) and chunk ⌊j / P⌋. The
     * work-items take blocks in turn from the counter next_block (an atomic: whichever work-item takes a block,
     * it traces the block's samples in order and writes the block's sums to slot j, so the output does not
     * depend on the assignment, the work-group size or the number of work-items). An image of few pixels thus
     * fills every group, and a work-item done early takes more blocks instead of idling beside a long path.
     * The host merges a pixel's blocks in a fixed order (render.py). */
    int npix = width * height;
    uint chunks = (sample_count + block_samples - 1) / block_samples, blocks = chunks * (uint)npix;
    SceneData sc;
    sc.spheres = spheres; sc.n_spheres = n_spheres;
    sc.disks = disks; sc.n_disks = n_disks;
    sc.rects = rects; sc.n_rects = n_rects;
    sc.tris = tris; sc.tri_info = tri_info; sc.nodes = nodes; sc.node_info = node_info; sc.n_nodes = n_nodes;
    sc.emitters = emitters; sc.emitter_info = emitter_info; sc.n_emitters = n_emitters;
    sc.env_emitter = env_emitter;
    sc.emit_tris = emit_tris; sc.emit_cdf = emit_cdf;
    sc.points = points; sc.n_points = n_points;
    sc.materials = materials;
    /* The scene's numbers of analytic shapes and point lights are also compile-time constants (features.py):
     * with them the loops over the shapes unroll and the closest-hit bookkeeping folds away. */
#ifdef N_SPHERES
    sc.n_spheres = N_SPHERES;
#endif
#ifdef N_DISKS
    sc.n_disks = N_DISKS;
#endif
#ifdef N_RECTS
    sc.n_rects = N_RECTS;
#endif
#ifdef N_POINTS
    sc.n_points = N_POINTS;
#endif
    sc.env_pdf_select = n_emitters > 0 ? (real)1 / n_emitters : 0;
    sc.offset_rel = offset_rel;
    record_cache_fill(&sc);
#ifdef SPECTRAL
    sc.spectra = spectra; sc.lambda_cdf = lambda_cdf; sc.cmf = cmf;
#endif
#ifdef TIME
    sc.tdata = tdata; sc.tmap = tmap;
#endif

    acc_t K[NACC], S1[NACC], S2[NACC];
    uint n[NACC], nn[NACC], ni[NACC];
    uint verts = 0;
    uint tail[TAIL_BINS];
    for (int i = 0; i < TAIL_BINS; ++i) tail[i] = 0;
    Sampler rng;
    PathState ps;
    bool virt = false;
    uint j = 0, s = 0, first = 0, end = 0;   /* the block in hand, its next sample and its sample range */
    int pix = 0;
#ifdef LOCKSTEP
    /* The work-group's paths advance in lockstep: each pass of the inner loop is one vertex of every path, and
     * the barriers split it in three parts that PoCL runs as loops over the work-items. The first records the
     * paths that ended and writes a finished block and takes the next; the second starts the next sample there
     * (regeneration: a dead path never stalls the group); the third is path_step, which LLVM vectorises across
     * the work-items, one path per SIMD lane. Every LOCKSTEP_CHECK vertices the group stops when no work-item
     * has work left. */
    __local int busy;
    bool have = false;   /* a block is in hand: a path of it is in flight or ended unrecorded */
    ps.done = true;
    for (;;) {
        for (int k = 0; k < LOCKSTEP_CHECK; ++k) {
            bool fresh = false;   /* this lane starts sample s now */
            if (ps.done) {
                if (have) sample_record(&sc, ps.L, virt, s == first + 1, K, S1, S2, n, nn, ni, tail);
                if (have && s == end) {
                    block_write(j, K, S1, S2, n, nn, ni, out_shift, out_s1, out_s2, out_n, out_nan, out_inf);
                    have = false;
                }
                if (!have) {
                    have = block_take(next_block, blocks, npix, sample_begin, sample_count, block_samples, &j, &pix,
                                      &first, &end, K, S1, S2, n, nn, ni);
                    s = first;
                }
                fresh = have;
            }
            barrier(CLK_LOCAL_MEM_FENCE);
            {   /* every lane forms a start and a fresh one keeps it: branch-free, so that LLVM can vectorise it */
                Sampler r0 = rng; PathState p0 = ps; bool v0 = virt;
#ifdef TIME
                real t0 = sc.time;
#endif
#ifdef SPECTRAL
                spec l0 = sc.lambda, w0 = sc.lambda_w;
#endif
                sample_start(&sc, sensor, pix, width, height, s, seed, &rng, &ps, &virt);
                if (!fresh) {
                    rng = r0; ps = p0; virt = v0;
#ifdef TIME
                    sc.time = t0;
#endif
#ifdef SPECTRAL
                    sc.lambda = l0; sc.lambda_w = w0;
#endif
                }
                s += fresh;
            }
            barrier(CLK_LOCAL_MEM_FENCE);
            {   /* unconditional: a predicated step would be costed as half a step per path by the vectoriser */
                bool idle = ps.done;
                uint dv = 0;
                path_step(&sc, &rng, &ps, max_depth, rr_start, &dv);
                verts += idle ? 0 : dv;
            }
            barrier(CLK_LOCAL_MEM_FENCE);
        }
        if (get_local_id(0) == 0) busy = 0;
        barrier(CLK_LOCAL_MEM_FENCE);
        if (have) busy = 1;
        barrier(CLK_LOCAL_MEM_FENCE);
        if (!busy) break;
    }
#else
    while (block_take(next_block, blocks, npix, sample_begin, sample_count, block_samples, &j, &pix, &first, &end,
                      K, S1, S2, n, nn, ni)) {
        for (s = first; s < end; ++s) {
            sample_start(&sc, sensor, pix, width, height, s, seed, &rng, &ps, &virt);
            while (!ps.done) path_step(&sc, &rng, &ps, max_depth, rr_start, &verts);
            sample_record(&sc, ps.L, virt, s == first, K, S1, S2, n, nn, ni, tail);
        }
        block_write(j, K, S1, S2, n, nn, ni, out_shift, out_s1, out_s2, out_n, out_nan, out_inf);
    }
#endif
    out_vertices[get_global_id(0)] = verts;
    for (int i = 0; i < TAIL_BINS; ++i)
        if (tail[i]) atomic_add(out_tail + i, tail[i]);
}
