/* rng.cl — counter-based random numbers.
 * pcg4d (Jarzynski & Olano, "Hash Functions for GPU Rendering", JCGT 9(3), 2020): a bijective hash of four
 * 32-bit words built from the PCG LCG step and a cross-multiplying mix, among the best of that study in
 * TestU01 quality at a few 32-bit multiplies. Input = (pixel, sample index, block, seed); each block gives
 * four words, so dimension d is word d % 4 of block d / 4 and a sample's numbers depend only on
 * (seed, pixel, sample index, dimension): images are reproducible whatever the work-group size, and batches of
 * disjoint sample ranges are independent. Each call site takes one whole block (camera: 2 of 4; a bounce:
 * BSDF 3 + roulette 1; NEE: choice 1 + point 3), so words are never picked by a run-time index. */

typedef struct { uint x, y, z, w; } uint4s;   /* four words as scalars (a uint4 would keep the step scalar, real.cl) */

INLINE uint4s pcg4d(uint x, uint y, uint z, uint w) {
    x = x * 1664525u + 1013904223u; y = y * 1664525u + 1013904223u;
    z = z * 1664525u + 1013904223u; w = w * 1664525u + 1013904223u;
    x += y * w; y += z * x; z += x * y; w += y * z;
    x ^= x >> 16u; y ^= y >> 16u; z ^= z >> 16u; w ^= w >> 16u;
    x += y * w; y += z * x; z += x * y; w += y * z;
    uint4s v; v.x = x; v.y = y; v.z = z; v.w = w;
    return v;
}

typedef struct { uint pixel, sample, block, seed; } Sampler;

INLINE void sampler_init(Sampler* s, uint pixel, uint sample, uint seed) {
    s->pixel = pixel; s->sample = sample; s->block = 0; s->seed = seed;
}

/* Four uniform numbers in [0, 1): 24 (fp32) or 32 (fp64) random bits each, never 1. */
typedef struct { real a, b, c, d; REAL_PAD4 } U4;   /* padded past 16 bytes (real.cl) */

INLINE U4 next4(Sampler* s) {
    uint4s w = pcg4d(s->pixel, s->sample, s->block, s->seed);
    s->block++;
    U4 u;
#ifdef REAL_FP64
    u.a = (real)w.x * 0x1p-32; u.b = (real)w.y * 0x1p-32; u.c = (real)w.z * 0x1p-32; u.d = (real)w.w * 0x1p-32;
#else
    u.a = (real)(w.x >> 8) * 0x1p-24f; u.b = (real)(w.y >> 8) * 0x1p-24f;
    u.c = (real)(w.z >> 8) * 0x1p-24f; u.d = (real)(w.w >> 8) * 0x1p-24f;
#endif
    return u;
}
