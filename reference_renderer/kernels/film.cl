/* film.cl — spectral mode (-DSPECTRAL): what a sample records. Channels 0–2 are CIE XYZ,
 *     X = ∫ L(λ) x̄(λ) dλ / ∫ ȳ dλ,   estimated as Σ_j w_j L(λ_j) x̄(λ_j) / ∫ȳ,  w_j = 1/(4 p(λ_j)) (spectrum.cl),
 * with the CIE 1931 2° matching functions of colour-science at 1 nm over [360, 830] (the table arrives divided
 * by ∫ȳ), linearly interpolated; channels 3 … 3 + SPECTRAL_BINS − 1 are the mean spectral radiance over equal
 * bins of width d = 470/B nm: (1/d) ∫_bin L dλ, estimated as Σ_j w_j L(λ_j) 1_bin(λ_j) / d. */
#ifndef SPECTRAL_BINS
#define SPECTRAL_BINS 0
#endif

INLINE real3 cmf_at(__global const real* cmf, real lam) {
    real x = lam - (real)LAMBDA_MIN;
    int i = max(0, min((int)x, LAMBDA_RANGE - 1));   /* λ = 830 exactly: last interval, t = 1 */
    real t = x - (real)i;
    __global const real* a = cmf + 3 * i;
    return add(mul(1 - t, load3(a)), mul(t, load3(a + 3)));
}

INLINE void film_record(__global const real* cmf, spec L, spec lam, spec w, real* v) {
    spec Lw = mul(L, w);                                 /* w_j = 1 / (4 p(λ_j)) */
    real3 xyz = add(add(add(mul(Lw.x, cmf_at(cmf, lam.x)), mul(Lw.y, cmf_at(cmf, lam.y))),
                        mul(Lw.z, cmf_at(cmf, lam.z))),
                    mul(Lw.w, cmf_at(cmf, lam.w)));
    v[0] = xyz.x; v[1] = xyz.y; v[2] = xyz.z;
#if SPECTRAL_BINS > 0
    for (int b = 0; b < SPECTRAL_BINS; ++b) v[3 + b] = 0;
    const real inv_d = (real)SPECTRAL_BINS / LAMBDA_RANGE;   /* 1 / d, d = 470 / B */
    real Lj[4] = {Lw.x, Lw.y, Lw.z, Lw.w}, lj[4] = {lam.x, lam.y, lam.z, lam.w};
    for (int j = 0; j < 4; ++j) {
        int b = min((int)((lj[j] - (real)LAMBDA_MIN) * inv_d), SPECTRAL_BINS - 1);
        v[3 + b] += Lj[j] * inv_d;
    }
#endif
}
