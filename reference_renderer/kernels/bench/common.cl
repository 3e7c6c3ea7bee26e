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
    float2 cs = sincos_turn(u2);   /* warp.cl */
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
