/* spectrum.cl — spectral mode (-DSPECTRAL): the path's wavelengths and the scene's spectra evaluated at them.
 *
 * Wavelengths: hero wavelength sampling (Wilkie, Nawaz, Droske, Weidlich & Hanika, "Hero Wavelength Spectral
 * Sampling", EGSR 2014), importance-sampled. One uniform number u is rotated into four, u_j = (u + j/4) mod 1,
 * and each is mapped through the inverse CDF of a pdf p(λ) on [360, 830) that is constant on each 1-nm bin:
 * λ_j = 360 + b + (u_j − C_b)/p_b for the bin b with C_b ≤ u_j < C_{b+1}, p_b = C_{b+1} − C_b (the host builds C
 * from the scene's emitted spectra weighted by x̄ + ȳ + z̄ and by the albedos' enclosure factor Σ_{j≤k} ρ̂^j, with
 * a uniform share, and rounds it to the random numbers' grid, so that a bin's probability is exactly p_b:
 * spectra.wavelength_cdf). Each λ_j alone has pdf p,
 * so with f the path's spectral contribution the estimator of ∫ f dλ is
 *     (1/4) Σ_j f(λ_j) / p(λ_j),
 * the weights 1/(4 p(λ_j)) travel with the path to the film (film.cl), and the four are stratified in the CDF
 * (one per quarter of probability). The path's directions do not depend on λ (no dispersion here: conductors'
 * (n, k) are not dispersive), so no MIS between wavelengths is needed; `spec` is a real4 of the path's values at
 * λ₀…λ₃. With a uniform CDF (p = 1/470) this is plain hero sampling, weight 470/4.
 *
 * Spectra: record [n, λ_0 … λ_{n−1}, v_0 … v_{n−1}] (reference_renderer/spectra.py), piecewise linear between
 * the nodes, a repeated node is a jump (right-continuous), constant beyond the ends. Evaluation is a binary
 * search for the last node λ_lo ≤ λ and linear interpolation to the next node λ_hi > λ, so lines of any width
 * and steps are exact, not resampled. */
#define LAMBDA_MIN   360
#define LAMBDA_MAX   830
#define LAMBDA_RANGE 470
#define HERO_COUNT   4

INLINE real wrap_unit(real x) { return x >= 1 ? x - 1 : x; }   /* x ∈ [0, 2) → [0, 1), exact */

/* λ = C⁻¹(u) on the piecewise-constant pdf, and 1/(HERO_COUNT p(λ)). */
INLINE real sample_lambda(__global const real* cdf, real u, real* w) {
    int lo = 0, hi = LAMBDA_RANGE;             /* invariant: C_lo ≤ u < C_hi (C_0 = 0, C_470 = 1 > u) */
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (cdf[mid] <= u) lo = mid; else hi = mid;
    }
    real p = cdf[lo + 1] - cdf[lo];            /* > 0: the pdf keeps a uniform share */
    *w = 1 / (HERO_COUNT * p);
    return fmin((real)LAMBDA_MIN + lo + (u - cdf[lo]) / p, (real)LAMBDA_MIN + lo + 1);
}

INLINE spec sample_wavelengths(__global const real* cdf, real u, spec* w) {
    real4 o = v4(u, wrap_unit(u + (real)0.25), wrap_unit(u + (real)0.5), wrap_unit(u + (real)0.75));
    real w0, w1, w2, w3;
    spec lam = v4(sample_lambda(cdf, o.x, &w0), sample_lambda(cdf, o.y, &w1), sample_lambda(cdf, o.z, &w2),
                  sample_lambda(cdf, o.w, &w3));
    *w = v4(w0, w1, w2, w3);
    return lam;
}

INLINE real spectrum_eval1(__global const real* s, real lam) {
    int n = (int)s[0];
    __global const real* w = s + 1;
    __global const real* v = s + 1 + n;
    if (n == 1 || lam < w[0]) return v[0];
    if (lam >= w[n - 1]) return v[n - 1];
    int lo = 0, hi = n - 1;                  /* invariant: w[lo] ≤ λ < w[hi] */
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (w[mid] <= lam) lo = mid; else hi = mid;
    }
    return v[lo] + (lam - w[lo]) * ((v[hi] - v[lo]) / (w[hi] - w[lo]));
}

/* The spectrum at `offset` of the table, at the path's four wavelengths. */
INLINE spec spectrum_eval4(__global const real* table, int offset, spec lam) {
    __global const real* s = table + offset;
    return v4(spectrum_eval1(s, lam.x), spectrum_eval1(s, lam.y), spectrum_eval1(s, lam.z),
              spectrum_eval1(s, lam.w));
}
