/* dielectric.cl — smooth dielectric interface: specular reflection and refraction (both delta lobes).
 * η = p[0] is the index inside (below the surface, z < 0) over outside. From the side of ω_o, with
 * cos θ_o = |ω_o.z| and the relative index η' = η (ω_o outside) or 1/η (inside), the Fresnel reflectance
 * F = fresnel_dielectric(cos θ_o, η') (microfacet.cl; F = 1 under total internal reflection) chooses:
 *   reflection  ω_i = (−ω_o.x, −ω_o.y, ω_o.z) with probability F, weight 1,
 *   refraction  ω_i = −ω_o/η' + (cos θ_o/η' − cos θ_t) n_o (Snell) with probability 1 − F, weight 1/η'²:
 * radiance crossing into the side of ω_o is scaled by (η_o/η_i)² (Veach 1997, §5.2, the non-symmetric
 * scattering of refraction; pbrt-v4 §9.5.2). The returned pdf is the discrete probability (F or 1 − F), flagged
 * BSDF_FLAG_DELTA; eval and pdf are zero for every pair of directions. Weights are multiplied by albedo. */

INLINE spec dielectric_eval(const Bsdf* b, real3 wi, real3 wo) { return spec_fill(0); }
INLINE real dielectric_pdf(const Bsdf* b, real3 wi, real3 wo) { return 0; }

INLINE BsdfSample dielectric_sample(const Bsdf* b, real3 wo, real3 u) {
    BsdfSample s;
    real eta = wo.z >= 0 ? b->p[0] : 1 / b->p[0];
    real co = fabs(wo.z);
    real F = fresnel_dielectric(co, eta);
    s.flags = BSDF_FLAG_DELTA;
    if (u.x < F) {
        s.wi = v3(-wo.x, -wo.y, wo.z);
        s.pdf = F;
        s.weight = b->albedo;
    } else {
        real ct = sqrt(fmax((real)0, 1 - (1 - co * co) / (eta * eta)));
        real sg = wo.z >= 0 ? 1 : -1;
        s.wi = normalize(v3(-wo.x / eta, -wo.y / eta, -sg * ct));
        s.pdf = 1 - F;
        s.weight = mul(b->albedo, 1 / (eta * eta));
        s.flags |= BSDF_FLAG_TRANSMISSION;
    }
    return s;
}
