/* warp.cl — maps from [0,1)² to directions and points, with their densities. */

/* Uniform point on the unit disk by the polar map r = √u₁, φ = 2πu₂ (area preserving: pdf 1/π). Cheaper
 * here than Shirley & Chiu's concentric map, whose lower distortion only pays with stratified samples. */
INLINE real2 square_to_disk(real2 u) {
    real r = sqrt(u.x), phi = (real)(2 * PI) * u.y;
    return (real2)(r * cos(phi), r * sin(phi));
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
    real phi = (real)(2 * PI) * u.y;
    return v3(r * cos(phi), r * sin(phi), z);
}

/* Uniform direction in the cone cos θ ≥ c around +z: z uniform in [c, 1]; pdf = 1/(2π(1 − c)). */
INLINE real3 square_to_cap(real2 u, real c) {
    real z = 1 - u.x * (1 - c);
    real r = sqrt(fmax((real)0, 1 - z * z));
    real phi = (real)(2 * PI) * u.y;
    return v3(r * cos(phi), r * sin(phi), z);
}

/* Uniform barycentrics on a triangle: (1 − √u₁, u₂√u₁) (Turk 1990; pbrt-v4 §A.5.5 uses another fold). */
INLINE real2 square_to_triangle(real2 u) {
    real s = sqrt(u.x);
    return (real2)(1 - s, u.y * s);
}
