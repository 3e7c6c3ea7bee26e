/* film.cl — spectral mode (-DSPECTRAL): what a sample records. Channels 0–2 are CIE XYZ,
 *     X = ∫ L(λ) x̄(λ) dλ / ∫ ȳ dλ,   estimated as (1/4) Σ_j L(λ_j) x̄(λ_j) / (p(λ_j) ∫ȳ),  p = 1/470 nm⁻¹,
 * with the CIE 1931 2° matching functions of colour-science at 1 nm over [360, 830] (the table arrives divided
 * by ∫ȳ), linearly interpolated; channels 3 … 3 + SPECTRAL_BINS − 1 are the mean spectral radiance over equal
 * bins of width w = 470/B nm: (1/w) ∫_bin L dλ, estimated as (1/4) Σ_j L(λ_j) 1_bin(λ_j) / (p w). */
#ifndef SPECTRAL_BINS
#define SPECTRAL_BINS 0
#endif

INLINE real3 cmf_at(__global const real* cmf, real lam) {
    real x = lam - (real)LAMBDA_MIN;
    int i = max(0, min((int)x, LAMBDA_RANGE - 1));   /* λ = 830 exactly: last interval, t = 1 */
    real t = x - (real)i;
    __global const real* a = cmf + 3 * i;
    return (1 - t) * load3(a) + t * load3(a + 3);
}

INLINE void film_record(__global const real* cmf, spec L, spec lam, real* v) {
    const real wgt = (real)LAMBDA_RANGE / HERO_COUNT;    /* 1 / (4 p(λ)) */
    real3 xyz = L.x * cmf_at(cmf, lam.x) + L.y * cmf_at(cmf, lam.y) + L.z * cmf_at(cmf, lam.z)
              + L.w * cmf_at(cmf, lam.w);
    xyz *= wgt;
    v[0] = xyz.x; v[1] = xyz.y; v[2] = xyz.z;
#if SPECTRAL_BINS > 0
    for (int b = 0; b < SPECTRAL_BINS; ++b) v[3 + b] = 0;
    const real wb = (real)SPECTRAL_BINS / HERO_COUNT;    /* 1 / (4 p(λ) w), w = 470 / B */
    real Lj[4] = {L.x, L.y, L.z, L.w}, lj[4] = {lam.x, lam.y, lam.z, lam.w};
    for (int j = 0; j < 4; ++j) {
        int b = min((int)((lj[j] - (real)LAMBDA_MIN) * ((real)SPECTRAL_BINS / LAMBDA_RANGE)), SPECTRAL_BINS - 1);
        v[3 + b] += Lj[j] * wb;
    }
#endif
}
