/* phong.cl — normalized Phong reflection in the form of Lafortune & Willems, "Using the modified Phong
 * reflectance model for physically based rendering", Tech. Rep. CW197, KU Leuven, 1994:
 *   f = albedo · (n + 2)/(2π) · cosⁿα,   cos α = max(0, ω_i·r),  r = 2 cos θ_o z − ω_o the mirror of ω_o.
 * cos α = 2 cos θ_i cos θ_o − ω_i·ω_o is symmetric, so f is reciprocal; the (n+2)/(2π) normalization makes the
 * albedo at normal incidence exactly `albedo` and below it elsewhere (the lobe is clipped by the horizon).
 * Sampling: the lobe cosⁿα around r, pdf (n + 1)/(2π) cosⁿα (Lafortune & Willems §4); directions below the
 * horizon are returned with pdf 0 (lost mass), and pdf() is 0 there. Parameters p[0]: exponent n. */

INLINE real phong_cos_alpha(real3 wi, real3 wo) { return 2 * wi.z * wo.z - dot(wi, wo); }

INLINE spec phong_eval(const Bsdf* b, real3 wi, real3 wo) {
    if (wi.z * wo.z <= 0) return spec_fill(0);
    real n = b->p[0], ca = phong_cos_alpha(wi, wo);
    if (ca <= 0) return spec_fill(0);
    return mul(b->albedo, (n + 2) * (real)(0.5 * INV_PI) * pow(ca, n));
}

INLINE real phong_pdf(const Bsdf* b, real3 wi, real3 wo) {
    if (wi.z * wo.z <= 0) return 0;
    real n = b->p[0], ca = phong_cos_alpha(wi, wo);
    if (ca <= 0) return 0;
    return (n + 1) * (real)(0.5 * INV_PI) * pow(ca, n);
}

INLINE BsdfSample phong_sample(const Bsdf* b, real3 wo, real3 u) {
    BsdfSample s; s.flags = 0; s.pdf = 0; s.weight = spec_fill(0);
    real n = b->p[0];
    /* cos α = (1 − u₁)^{1/(n+1)} has density (n+1) cosⁿα sin α on [0, π/2]: the CDF of cos α is c^{n+1}. */
    real ca = pow(1 - u.x, 1 / (n + 1));
    real sa = sqrt(fmax((real)0, 1 - ca * ca));
    real2 cs = sincos_turn(u.y);
    Frame fr = frame_from_normal(v3(-wo.x, -wo.y, wo.z));   /* the mirror direction r */
    s.wi = to_world(&fr, v3(sa * cs.x, sa * cs.y, ca));
    s.pdf = phong_pdf(b, s.wi, wo);
    if (!(s.pdf > 0)) return s;   /* 0 (below the horizon), or a NaN handed on to be counted */
    s.weight = mul(phong_eval(b, s.wi, wo), fabs(s.wi.z) / s.pdf);
    return s;
}
