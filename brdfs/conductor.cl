/* conductor.cl — rough conductor: a microfacet BRDF (Cook & Torrance 1982 in the form of Walter et al. 2007,
 * eq. 20) with a GGX or Beckmann distribution, height-correlated Smith masking-shadowing (Heitz 2014 eq. 99),
 * and the Fresnel reflectance of a complex index n + ik:
 *   f(ω_i, ω_o) = albedo · F(ω_o·h) D(h) G₂(ω_i, ω_o) / (4 |cos θ_i| |cos θ_o|),   h = (ω_i + ω_o)/|ω_i + ω_o|.
 * Two-sided: seen from below, the configuration is mirrored to the upper side. Sampling draws h from the
 * visible normals of ω_o (microfacet.cl) and reflects ω_o about it, so
 *   pdf(ω_i) = D_ωo(h) / (4 ω_o·h) = G₁(ω_o) D(h) / (4 cos θ_o)   (Walter eq. 14 for the Jacobian 1/(4 ω_o·h))
 * and the weight f cos θ_i / pdf = albedo · F G₂ / G₁(ω_o) ≤ 1. Reflections that fall below the horizon are
 * returned with pdf 0 (the lost mass of single-scattering models).
 * Parameters p[0..3]: alpha, distribution (0 GGX, 1 Beckmann), eta n, k. Table in conductor.py. */

INLINE spec conductor_eval(const Bsdf* b, real3 wi, real3 wo) {
    if (wi.z * wo.z <= 0) return spec_fill(0);
    if (wo.z < 0) { wi.z = -wi.z; wo.z = -wo.z; }
    real alpha = b->p[0]; int dist = (int)b->p[1];
    real3 h = normalize(add(wi, wo));
    real F = fresnel_conductor(dot(wo, h), b->p[2], b->p[3]);
    real v = F * mf_D(dist, alpha, h) * mf_G2(dist, alpha, wi, wo) / (4 * wi.z * wo.z);
    return mul(b->albedo, v);
}

INLINE real conductor_pdf(const Bsdf* b, real3 wi, real3 wo) {
    if (wi.z * wo.z <= 0) return 0;
    if (wo.z < 0) { wi.z = -wi.z; wo.z = -wo.z; }
    real alpha = b->p[0]; int dist = (int)b->p[1];
    real3 h = normalize(add(wi, wo));
    return mf_G1(dist, alpha, wo) * mf_D(dist, alpha, h) / (4 * wo.z);
}

INLINE BsdfSample conductor_sample(const Bsdf* b, real3 wo, real3 u) {
    BsdfSample s; s.flags = 0; s.pdf = 0; s.weight = spec_fill(0);
    real sg = wo.z < 0 ? -1 : 1;
    real3 w = v3(wo.x, wo.y, sg * wo.z);
    s.wi = v3(0, 0, sg);
    if (!(w.z > 0)) return s;
    real alpha = b->p[0]; int dist = (int)b->p[1];
    real3 m = mf_sample_visible(dist, alpha, w, u);
    real om = dot(w, m);
    real3 wi = sub(mul(2 * om, m), w);                 /* mirror reflection about m */
    s.wi = v3(wi.x, wi.y, sg * wi.z);
    if (!(wi.z > 0) || !(om > 0)) return s;
    s.pdf = conductor_pdf(b, s.wi, wo);
    if (!(s.pdf > 0)) return s;   /* 0 (below the horizon), or a NaN handed on to be counted */
    s.weight = mul(conductor_eval(b, s.wi, wo), fabs(s.wi.z) / s.pdf);
    return s;
}
