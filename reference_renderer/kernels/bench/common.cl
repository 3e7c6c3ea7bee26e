/* common.cl — what the single-purpose kernels of kernels/bench/ share (fredholm/bench.py prepends it, after
 * real.cl and warp.cl): their random numbers, the cosine-weighted direction, and the lockstep kernels' test of
 * whether any work-item of the group has samples left. */
inline uint hash_u(uint x) {   /* lowbias32 integer hash (C. Wellons, 2018) */
    x ^= x >> 16; x *= 0x7feb352dU; x ^= x >> 15; x *= 0x846ca68bU; x ^= x >> 16;
    return x;
}
/* a counter through the hash: st is (pixel, sample) mixed once, then incremented per number */
inline float rnd(uint* st) { uint h = hash_u(*st); *st += 0x9E3779B9u; return (float)(h >> 8) * 0x1p-24f; }

/* A cosine-weighted direction about the unit normal n (pdf cos θ/π, Malley's method: a uniform point of the unit
 * disk, r = √u₁, φ = 2πu₂, lifted to z = √(1 − r²)), in the branchless orthonormal basis of frame.cl (Duff et al.
 * 2017), on scalars so that the lockstep kernels keep no vector-typed value. Returns cos θ = z. */
INLINE float cosine_about(float nx, float ny, float nz, float u1, float u2, float* dx, float* dy, float* dz) {
    float r = sqrt(u1);
    real2 cs = sincos_turn(u2);   /* warp.cl */
    float sgn = copysign(1.0f, nz), a = -1.0f / (sgn + nz), b = nx * ny * a;
    float tx = 1 + sgn * nx * nx * a, ty = sgn * b, tz = -sgn * nx;
    float bx = b, by = sgn + ny * ny * a, bz = -ny;
    float z = sqrt(fmax(0.0f, 1.0f - r * r)), u = r * cs.x, v = r * cs.y;
    *dx = u * tx + v * bx + z * nx; *dy = u * ty + v * by + z * ny; *dz = u * tz + v * bz + z * nz;
    return z;
}

/* Lockstep: after a run of steps, does any work-item of the group have samples left? (`mine`: this one has.) The
 * group's paths then all stop together; the next write to *busy comes after the next run's barriers. */
INLINE int group_busy(__local int* busy, int mine) {
    if (get_local_id(0) == 0) *busy = 0;
    barrier(CLK_LOCAL_MEM_FENCE);
    if (mine) *busy = 1;
    barrier(CLK_LOCAL_MEM_FENCE);
    return *busy;
}

/* The interior scenes' camera: a 90° pinhole at the centre looking down −z, the pixel (pix % width, pix / width)
 * jittered by the next two numbers of st; the unit direction. */
INLINE void centre_camera_dir(int pix, int width, int height, uint* st, float* dx, float* dy, float* dz) {
    float px = (2.0f * ((pix % width) + rnd(st)) / width - 1.0f);
    float py = (1.0f - 2.0f * ((pix / width) + rnd(st)) / height);
    float il = 1 / sqrt(px * px + py * py + 1.0f);
    *dx = px * il; *dy = py * il; *dz = -il;
}

/* Throughput roulette after a bounce that scales β by ρ: survive with q = min(1, β), then β /= q. Always draws
 * one number; returns 1 when the path ends. */
INLINE int roulette(float* beta, float rho, uint* st) {
    *beta *= rho;
    float q = fmin(1.0f, *beta);
    int die = rnd(st) >= q;
    *beta /= q;
    return die;
}

/* Lockstep: a path that has ended (`ended`, on a work-item with samples left) adds L and L² to the sums and
 * counts one sample. */
INLINE void record_path(int ended, float L, float* sum, float* sum2, uint* s) {
    *sum += ended ? L : 0.0f;
    *sum2 += ended ? L * L : 0.0f;
    *s += ended;
}
