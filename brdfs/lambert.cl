/* lambert.cl — Lambertian reflection, two-sided.
 * f(ω_i, ω_o) = ρ/π when ω_i and ω_o are on the same side of the surface, else 0.
 * Sampling: cosine-weighted hemisphere on the side of ω_o (Malley's method), pdf = |cos θ_i|/π, so that
 * weight = f |cos θ_i| / pdf = ρ exactly. Parameters: albedo ρ ∈ [0, 1] per channel. Twin: lambert.py. */

INLINE spec lambert_eval(const Bsdf* b, real3 wi, real3 wo) {
    return (wi.z * wo.z > 0) ? mul(b->albedo, (real)INV_PI) : spec_fill(0);
}

INLINE real lambert_pdf(const Bsdf* b, real3 wi, real3 wo) { return cosine_pdf_beside(wi, wo); }

INLINE BsdfSample lambert_sample(const Bsdf* b, real3 wo, real3 u) {
    BsdfSample s;
    s.wi = cosine_direction_beside(v2(u.x, u.y), wo);
    s.pdf = fabs(s.wi.z) * (real)INV_PI;
    s.weight = (s.pdf > 0) ? b->albedo : spec_fill(0);
    s.flags = 0;
    return s;
}
