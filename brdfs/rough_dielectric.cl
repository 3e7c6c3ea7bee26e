/* rough_dielectric.cl — rough dielectric interface (Walter, Marschner, Li, Torrance, EGSR 2007): GGX
 * microfacets that reflect and refract, height-correlated Smith G₂ (Heitz 2014 eq. 99), dielectric Fresnel.
 * η = p[1] is the index inside (z < 0) over outside. All formulas use the relative index of ω_i's side over
 * ω_o's side, e = η (ω_o outside) or 1/η (ω_o inside), and the configuration mirrored so that ω_o.z > 0.
 *
 * Reflection (ω_i, ω_o on one side), h = normalize(ω_i + ω_o) (Walter eq. 20):
 *   f_r = F(ω_o·h) D(h) G₂ / (4 |cos θ_i| |cos θ_o|)
 * Transmission (opposite sides), h = ±normalize(ω_o + e ω_i), oriented to z > 0 (Walter eq. 16), required
 * (ω_o·h) cos θ_o > 0 and (ω_i·h) cos θ_i > 0 (the sidedness of G, Walter eq. 23):
 *   f_t = (1 − F(ω_o·h)) D(h) G₂ |ω_i·h| |ω_o·h| / (|cos θ_i| |cos θ_o| (ω_i·h + (ω_o·h)/e)²) · 1/e²
 * which is Walter eq. 21, η_o² ⁄ (η_i(ω_i·h) + η_o(ω_o·h))², with the factor 1/e² = (η_o/η_i)² written apart:
 * it is the radiance scaling. Convention: RADIANCE transport (the tracer follows paths from the sensor and
 * carries radiance), so f is not symmetric; it obeys the generalized reciprocity of Veach 1997 eq. 5.14,
 *   f(ω_i, ω_o) / η_o² = f(ω_o, ω_i) / η_i²,   η_o, η_i the indices on the sides of ω_o, ω_i.
 * Total internal reflection: F = 1, so f_t = 0 and all the energy is in f_r.
 *
 * Sampling (Walter §5.3 with visible normals instead of D(m)(m·n)): m from the GGX visible normals of ω_o
 * (microfacet.cl); reflect with probability F(ω_o·m), otherwise refract by Snell about m. Densities:
 *   reflection   pdf = F · D_ωo(h) / (4 ω_o·h) = F G₁(ω_o) D(h) / (4 cos θ_o)       (Jacobian, Walter eq. 14)
 *   transmission pdf = (1 − F) D_ωo(h) |ω_i·h| / (ω_i·h + (ω_o·h)/e)²                (Jacobian, Walter eq. 17,
 *                      e²|ω_i·h| / (e(ω_i·h) + ω_o·h)², divided through by e²)
 * so the weights are G₂/G₁(ω_o) (reflection) and G₂/(G₁(ω_o) e²) (transmission). Directions that leave on
 * the wrong side are the lost mass (pdf 0, weight 0).
 *
 * η = 1 exactly: no interface. F = 0 and every microfacet refracts ω_o into −ω_o, so the BSDF is the delta
 * pass-through ω_i = −ω_o, weight 1, flagged DELTA | TRANSMISSION; eval and pdf are 0.
 * Parameters p[0..1]: alpha (GGX), eta. Table and valid ranges in rough_dielectric.py. */

/* The microfacet normal of a pair of directions in the mirrored frame (w.z > 0), and whether the pair is a
 * refraction: h = normalize(wi + wo) for reflection, normalize(wo + e·wi) for refraction, made to point up. */
INLINE real3 rough_dielectric_half(real3 wi, real3 w, real e, bool refr) {
    real3 h = refr ? add(w, mul(e, wi)) : add(wi, w);
    h = normalize(h);
    return h.z < 0 ? neg(h) : h;
}

/* What eval and pdf share: for the pair (ω_i, ω_o), the relative index e, the configuration mirrored to
 * ω_o.z > 0 (in place), whether it refracts, h, ω_o·h, ω_i·h and F(ω_o·h). False where f and the pdf are 0:
 * η = 1 (the delta pass-through), a grazing direction, or h on the wrong side of either direction. */
typedef struct { real e, oh, ih, F; real3 h; bool refr; } RoughDielectricPair;

INLINE bool rough_dielectric_pair(const Bsdf* b, real3* wi, real3* wo, RoughDielectricPair* q) {
    real eta = b->p[1];
    if (eta == 1 || wo->z == 0 || wi->z == 0) return false;
    q->e = wo->z > 0 ? eta : 1 / eta;
    if (wo->z < 0) { wi->z = -wi->z; wo->z = -wo->z; }
    q->refr = wi->z < 0;
    q->h = rough_dielectric_half(*wi, *wo, q->e, q->refr);
    q->oh = dot(*wo, q->h); q->ih = dot(*wi, q->h);
    if (!(q->oh > 0) || !(q->ih * wi->z > 0)) return false;
    q->F = fresnel_dielectric(q->oh, q->e);
    return true;
}

INLINE spec rough_dielectric_eval(const Bsdf* b, real3 wi, real3 wo) {
    RoughDielectricPair q;
    if (!rough_dielectric_pair(b, &wi, &wo, &q)) return spec_fill(0);
    real alpha = b->p[0], e = q.e, oh = q.oh, ih = q.ih, F = q.F;
    real DG = mf_D(MF_GGX, alpha, q.h) * mf_G2(MF_GGX, alpha, wi, wo);
    if (!q.refr) return mul(b->albedo, F * DG / (4 * wi.z * wo.z));
    real den = ih + oh / e;
    real v = (1 - F) * DG * fabs(ih) * oh / (fabs(wi.z) * wo.z * den * den);
    return mul(b->albedo, v / (e * e));
}

INLINE real rough_dielectric_pdf(const Bsdf* b, real3 wi, real3 wo) {
    RoughDielectricPair q;
    if (!rough_dielectric_pair(b, &wi, &wo, &q)) return 0;
    real alpha = b->p[0], e = q.e, oh = q.oh, ih = q.ih, F = q.F;
    real dvis = mf_G1(MF_GGX, alpha, wo) * mf_D(MF_GGX, alpha, q.h) / wo.z;   /* D_ωo(h) / (ω_o·h) */
    if (!q.refr) return F * dvis / 4;
    real den = ih + oh / e;
    return (1 - F) * dvis * oh * fabs(ih) / (den * den);
}

INLINE BsdfSample rough_dielectric_sample(const Bsdf* b, real3 wo, real3 u) {
    BsdfSample s; s.flags = 0; s.pdf = 0; s.weight = spec_fill(0);
    real eta = b->p[1];
    if (eta == 1) {   /* no interface: the delta pass-through */
        s.wi = neg(wo); s.pdf = 1; s.weight = b->albedo; s.flags = BSDF_FLAG_DELTA | BSDF_FLAG_TRANSMISSION;
        return s;
    }
    real sg = wo.z < 0 ? -1 : 1;
    real3 w = v3(wo.x, wo.y, sg * wo.z);
    s.wi = v3(0, 0, sg);
    if (!(w.z > 0)) return s;
    real alpha = b->p[0];
    real e = sg > 0 ? eta : 1 / eta;
    real3 m = mf_sample_visible(MF_GGX, alpha, w, u);
    real om = dot(w, m);
    if (!(om > 0)) return s;
    real F = fresnel_dielectric(om, e);
    real3 wi;
    if (u.z < F) {
        wi = sub(mul(2 * om, m), w);                            /* mirror reflection about m */
        if (!(wi.z > 0)) { s.wi = v3(wi.x, wi.y, sg * wi.z); return s; }
    } else {
        real ct = sqrt(fmax((real)0, 1 - (1 - om * om) / (e * e)));   /* Snell about m, cos θ_t on the far side */
        wi = normalize(add(div(neg(w), e), mul(om / e - ct, m)));
        s.flags = BSDF_FLAG_TRANSMISSION;
        if (!(wi.z < 0)) { s.wi = v3(wi.x, wi.y, sg * wi.z); return s; }
    }
    s.wi = v3(wi.x, wi.y, sg * wi.z);
    s.pdf = rough_dielectric_pdf(b, s.wi, wo);
    if (!(s.pdf > 0)) return s;   /* 0, or a NaN handed on to be counted */
    s.weight = mul(rough_dielectric_eval(b, s.wi, wo), fabs(s.wi.z) / s.pdf);
    return s;
}
