/* spectrum.cl — spectral mode (-DSPECTRAL): the path's wavelengths and the scene's spectra evaluated at them.
 *
 * Wavelengths: hero wavelength sampling (Wilkie, Nawaz, Droske, Weidlich & Hanika, "Hero Wavelength Spectral
 * Sampling", EGSR 2014). One uniform number u gives the hero λ₀ = 360 + 470 u nm and the three others are
 * rotated by equal offsets of the range, λ_j = 360 + 470 ((u + j/4) mod 1), j = 0…3. Each λ_j alone is uniform on
 * [360, 830) (pdf p(λ) = 1/470 nm⁻¹), so with f the path's spectral contribution the estimator of ∫ f dλ is
 *     (1/4) Σ_j f(λ_j) / p(λ_j) = (470/4) Σ_j f(λ_j),
 * and the four are stratified over the range (one per quarter, after rotation). The path's directions do not
 * depend on λ (no dispersion here: conductors' (n, k) are not dispersive), so no MIS between wavelengths is
 * needed; `spec` is the 4-wide vector of the path's values at λ₀…λ₃.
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

INLINE spec sample_wavelengths(real u) {
    real4 o = (real4)(u, wrap_unit(u + (real)0.25), wrap_unit(u + (real)0.5), wrap_unit(u + (real)0.75));
    return (real)LAMBDA_MIN + (real)LAMBDA_RANGE * o;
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
    return (spec)(spectrum_eval1(s, lam.x), spectrum_eval1(s, lam.y), spectrum_eval1(s, lam.z),
                  spectrum_eval1(s, lam.w));
}
