/* warp.cl — maps from [0,1)² to directions and points, with their densities. */

/* (cos 2πu, sin 2πu) for u in [0, 1) by polynomials, inlined: PoCL's sinf and cosf are calls into the math
 * library with a general argument reduction, which this fixed range does not need.
 * With x = 2π(u − ½) ∈ [−π, π) and h = x/2 ∈ [−π/2, π/2): cos 2πu = −cos x = 2 sin²h − 1 and
 * sin 2πu = −sin x = −2 sin h cos h. sin h and cos h are their Taylor series to h¹⁵ and h¹⁴ (fp32) or h²³ and h²²
 * (fp64); the first omitted term bounds the truncation, |h|^(n+1)/(n+1)! ≤ (π/2)¹⁶/16! ≈ 7e-11 (fp32) and
 * (π/2)²⁴/24! ≈ 8e-20 (fp64), far below the unit roundoff; the rounding of h and of the Horner and double-angle
 * steps leaves |error| ≤ 12 · 2⁻²⁴ (fp32) or 12 · 2⁻⁵³ (fp64), tested in tests/test_warp.py — finer than the
 * quantisation of 2πu by the 24 or 32 random bits of u. */
INLINE real2 sincos_turn(real u) {
    real h = (real)PI * (u - (real)0.5), h2 = h * h;
#ifdef REAL_FP64
    real s = h * (1 - h2 / 6 * (1 - h2 / 20 * (1 - h2 / 42 * (1 - h2 / 72 * (1 - h2 / 110 * (1 - h2 / 156
               * (1 - h2 / 210 * (1 - h2 / 272 * (1 - h2 / 342 * (1 - h2 / 420 * (1 - h2 / 506)))))))))));
    real c = 1 - h2 / 2 * (1 - h2 / 12 * (1 - h2 / 30 * (1 - h2 / 56 * (1 - h2 / 90 * (1 - h2 / 132
               * (1 - h2 / 182 * (1 - h2 / 240 * (1 - h2 / 306 * (1 - h2 / 380 * (1 - h2 / 462))))))))));
#else
    real s = h * (1 - h2 / 6 * (1 - h2 / 20 * (1 - h2 / 42 * (1 - h2 / 72 * (1 - h2 / 110 * (1 - h2 / 156
               * (1 - h2 / 210)))))));
    real c = 1 - h2 / 2 * (1 - h2 / 12 * (1 - h2 / 30 * (1 - h2 / 56 * (1 - h2 / 90 * (1 - h2 / 132
               * (1 - h2 / 182))))));
#endif
    return v2(2 * s * s - 1, -2 * s * c);
}

/* Uniform point on the unit disk by the polar map r = √u₁, φ = 2πu₂ (area preserving: pdf 1/π). Cheaper
 * here than Shirley & Chiu's concentric map, whose lower distortion only pays with stratified samples. */
INLINE real2 square_to_disk(real2 u) {
    real r = sqrt(u.x);
    return mul(r, sincos_turn(u.y));
}

/* Cosine-weighted hemisphere around +z (Malley's method): lift a uniform disk point; pdf = cos θ / π.
 * With the polar map r² = u₁, so z = √(1 − u₁) is computed directly: 1 − x² − y² would round to 0 for u₁
 * near 1 and return a horizon sample of pdf 0. Since u₁ ≤ 1 − 2⁻²⁴, z ≥ 2⁻¹². */
INLINE real3 square_to_cosine_hemisphere(real2 u) {
    real2 d = square_to_disk(u);
    return v3(d.x, d.y, sqrt(1 - u.x));
}

/* Cosine-weighted direction on the side of the hemisphere where ω_o is (two-sided diffuse models), and its
 * density |cos θ_i|/π, zero when ω_i and ω_o lie on opposite sides. */
INLINE real3 cosine_direction_beside(real2 u, real3 wo) {
    real3 w = square_to_cosine_hemisphere(u);
    if (wo.z < 0) w.z = -w.z;
    return w;
}
INLINE real cosine_pdf_beside(real3 wi, real3 wo) { return (wi.z * wo.z > 0) ? fabs(wi.z) * (real)INV_PI : 0; }

/* Uniform direction on the unit sphere: z uniform in [−1, 1] (Archimedes); pdf = 1/(4π). */
INLINE real3 square_to_sphere(real2 u) {
    real z = 1 - 2 * u.x;
    real r = sqrt(fmax((real)0, 1 - z * z));
    real2 cs = sincos_turn(u.y);
    return v3(r * cs.x, r * cs.y, z);
}

/* Uniform direction in the cone cos θ ≥ c around +z: z uniform in [c, 1]; pdf = 1/(2π(1 − c)). */
INLINE real3 square_to_cap(real2 u, real c) {
    real z = 1 - u.x * (1 - c);
    real r = sqrt(fmax((real)0, 1 - z * z));
    real2 cs = sincos_turn(u.y);
    return v3(r * cs.x, r * cs.y, z);
}

/* Uniform barycentrics on a triangle: (1 − √u₁, u₂√u₁) (Turk 1990; pbrt-v4 §A.5.5 uses another fold). */
INLINE real2 square_to_triangle(real2 u) {
    real s = sqrt(u.x);
    return v2(1 - s, u.y * s);
}
