/* compensated_conductor.cl — GGX conductor with the multiple-scattering compensation of Kulla & Conty,
 * "Revisiting Physically Based Shading at Imageworks", SIGGRAPH 2017 course (slides 18–21).
 *
 * The single-scattering lobe is conductor.cl's (GGX, height-correlated G₂, complex-index Fresnel): it loses the
 * energy M(μ) = 1 − E(μ) of light that the microsurface scatters more than once (E: its directional albedo with
 * F = 1). The compensation adds the diffuse-like lobe
 *   f_ms(ω_i, ω_o) = F_ms · M(μ_i) M(μ_o) / (π M_avg),   M_avg = 2 ∫₀¹ M(μ) μ dμ,
 * whose albedo is ∫ f_ms cos θ_i dω_i = F_ms M(μ_o) exactly, so with F = 1 the total albedo is E + M = 1
 * (a flat white furnace). For a Fresnel F(μ) below 1 the light lost at each extra bounce is tinted by
 *   F_avg = 2 ∫₀¹ F(μ) μ dμ,   F_ms = F_avg² E_avg / (1 − F_avg (1 − E_avg))      (Kulla & Conty slide 21)
 * per channel with F_avg multiplied by the albedo tint (E_avg = 1 − M_avg; F_ms = 1 when F_avg = 1).
 *
 * M(μ) is a table of MC_TABLE values at μ_j = μ₀ + (1 − μ₀)(j/(N−1))³ (dense at grazing, where M changes
 * fastest for small α), read with linear interpolation and held constant below μ₀; M_avg is the exact
 * 2∫M_lin(μ)μdμ of that interpolant, so the identity ∫ f_ms cos = F_ms M(μ_o) holds for the table as used.
 * Both are computed in float64 by compensated_conductor.py.
 *
 * Sampling: a one-sample mixture. With probability q = M(μ_o) (the share of the compensation lobe in the
 * F = 1 albedo) a cosine-weighted direction on ω_o's side, otherwise conductor.cl's visible-normal
 * reflection; pdf = (1 − q) pdf_ss + q |cos θ_i|/π, weight = f |cos θ_i| / pdf (u.z picks the lobe: the GGX
 * visible-normal sampler uses only u.x, u.y).
 * Parameters p[0..]: alpha, 0 (GGX, conductor.cl's distribution slot), n, k, M_avg, F_avg, M(μ_0..μ_{N−1}). */

#define MC_TABLE 48
#define MC_MU0 ((real)1e-5)

/* M(μ) by linear interpolation: the node index is (N − 1)·∛((μ − μ₀)/(1 − μ₀)). */
INLINE real kc_missing(const Bsdf* b, real mu) {
    MaterialRec t = b->p + 6;
    real x = (MC_TABLE - 1) * cbrt(fmax((real)0, (mu - MC_MU0) / (1 - MC_MU0)));
    int j = (int)x;
    if (j > MC_TABLE - 2) j = MC_TABLE - 2;   /* the last interval holds μ = 1 */
    /* linear in μ between the nodes μ_j and μ_{j+1} (not in x) */
    real sj = (real)j / (MC_TABLE - 1), sk = (real)(j + 1) / (MC_TABLE - 1);
    real mj = MC_MU0 + (1 - MC_MU0) * sj * sj * sj, mk = MC_MU0 + (1 - MC_MU0) * sk * sk * sk;
    real w = fmin((real)1, fmax((real)0, (mu - mj) / (mk - mj)));
    return t[j] + (t[j + 1] - t[j]) * w;
}

/* F_ms per channel from the tinted average Fresnel albedo·F_avg and E_avg = 1 − M_avg. */
INLINE real kc_fms1(real fa, real mavg) { return fa * fa * (1 - mavg) / (1 - fa * mavg); }
INLINE spec kc_fms(const Bsdf* b) {
    real mavg = b->p[4];
    spec fa = mul(b->albedo, b->p[5]);
#ifdef SPECTRAL
    return v4(kc_fms1(fa.x, mavg), kc_fms1(fa.y, mavg), kc_fms1(fa.z, mavg), kc_fms1(fa.w, mavg));
#elif defined(GREY)
    return kc_fms1(fa, mavg);
#else
    return v3(kc_fms1(fa.x, mavg), kc_fms1(fa.y, mavg), kc_fms1(fa.z, mavg));
#endif
}

INLINE spec compensated_conductor_eval(const Bsdf* b, real3 wi, real3 wo) {
    if (wi.z * wo.z <= 0) return spec_fill(0);
    spec f = conductor_eval(b, wi, wo);
    real mavg = b->p[4];
    if (!(mavg > 0)) return f;
    real ms = kc_missing(b, fabs(wi.z)) * kc_missing(b, fabs(wo.z)) / ((real)PI * mavg);
    return add(f, mul(kc_fms(b), ms));
}

INLINE real compensated_conductor_pdf(const Bsdf* b, real3 wi, real3 wo) {
    if (wi.z * wo.z <= 0) return 0;
    real q = fmin((real)1, kc_missing(b, fabs(wo.z)));
    return (1 - q) * conductor_pdf(b, wi, wo) + q * fabs(wi.z) * (real)INV_PI;
}

INLINE BsdfSample compensated_conductor_sample(const Bsdf* b, real3 wo, real3 u) {
    real q = fmin((real)1, kc_missing(b, fabs(wo.z)));
    BsdfSample s;
    if (u.z < q) {
        s.flags = 0;
        s.wi = cosine_direction_beside(v2(u.x, u.y), wo);
    } else {
        s = conductor_sample(b, wo, u);
        if (!(s.pdf > 0)) return s;   /* reflected below the horizon: the lost mass of the first lobe */
    }
    s.pdf = compensated_conductor_pdf(b, s.wi, wo);
    s.weight = spec_fill(0);
    if (!(s.pdf > 0)) return s;   /* 0 (below the horizon), or a NaN handed on to be counted */
    s.weight = mul(compensated_conductor_eval(b, s.wi, wo), fabs(s.wi.z) / s.pdf);
    return s;
}
