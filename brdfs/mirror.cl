/* mirror.cl — a smooth conductor: perfect specular reflection ω_i = (−ω_o.x, −ω_o.y, ω_o.z) weighted by the
 * unpolarized Fresnel reflectance of the complex index n + ik at cos θ_o (fresnel_conductor, microfacet.cl),
 * times the albedo tint. A delta lobe: eval and pdf are zero for every pair of directions; sample returns the
 * discrete probability 1, flagged BSDF_FLAG_DELTA. Two-sided. Parameters p[0..1]: eta n, k. Twin: mirror.py. */

INLINE spec mirror_eval(const Bsdf* b, real3 wi, real3 wo) { return spec_fill(0); }
INLINE real mirror_pdf(const Bsdf* b, real3 wi, real3 wo) { return 0; }

INLINE BsdfSample mirror_sample(const Bsdf* b, real3 wo, real3 u) {
    BsdfSample s;
    s.wi = v3(-wo.x, -wo.y, wo.z);
    s.pdf = 1;
    s.weight = mul(b->albedo, fresnel_conductor(fabs(wo.z), b->p[0], b->p[1]));
    s.flags = BSDF_FLAG_DELTA;
    return s;
}
