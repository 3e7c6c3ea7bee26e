/* oren_nayar.cl — Oren–Nayar rough diffuse reflection in Fujii's form ("A tiny improvement of Oren-Nayar
 * reflectance model", 2012):
 *   f = albedo · (A + B s/t),  s = ω_i·ω_o − cos θ_i cos θ_o,  t = 1 if s ≤ 0 else max(cos θ_i, cos θ_o),
 *   A = 1/(π + (π/2 − 2/3)σ),  B = σ A,   σ ∈ [0, 1] the roughness.
 * Reciprocal (s and t are symmetric) and two-sided (same-side pairs only). Sampling: cosine hemisphere on the
 * side of ω_o, pdf |cos θ_i|/π, weight f π. Directional albedo in closed form: see oren_nayar.py.
 * Parameters p[0]: roughness σ. */

INLINE spec oren_nayar_eval(const Bsdf* b, real3 wi, real3 wo) {
    if (wi.z * wo.z <= 0) return spec_fill(0);
    real ci = fabs(wi.z), co = fabs(wo.z);
    real sigma = b->p[0];
    real A = 1 / ((real)PI + ((real)(PI / 2) - (real)(2.0 / 3.0)) * sigma);
    real s = dot(wi, wo) - wi.z * wo.z;
    real t = s > 0 ? fmax(ci, co) : 1;
    return mul(b->albedo, A + sigma * A * s / t);
}

INLINE real oren_nayar_pdf(const Bsdf* b, real3 wi, real3 wo) { return cosine_pdf_beside(wi, wo); }

INLINE BsdfSample oren_nayar_sample(const Bsdf* b, real3 wo, real3 u) {
    BsdfSample s;
    s.wi = cosine_direction_beside(v2(u.x, u.y), wo);
    s.pdf = oren_nayar_pdf(b, s.wi, wo);
    s.weight = (s.pdf > 0) ? mul(oren_nayar_eval(b, s.wi, wo), fabs(s.wi.z) / s.pdf) : spec_fill(0);
    if (s.pdf < 0) s.pdf = 0;   /* a NaN stays NaN: the integrator counts it */
    s.flags = 0;
    return s;
}
