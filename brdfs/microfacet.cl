/* microfacet.cl — what the microfacet models share: Fresnel equations, the GGX and Beckmann normal
 * distributions, Smith masking, and visible-normal sampling. Local frame, z = macro normal. Twin: microfacet.py.
 *
 * Sources
 *   Walter, Marschner, Li, Torrance, "Microfacet Models for Refraction through Rough Surfaces", EGSR 2007.
 *   Heitz, "Understanding the Masking-Shadowing Function in Microfacet-Based BRDFs", JCGT 3(2), 2014.
 *   Heitz & d'Eon, "Importance Sampling Microfacet-Based BSDFs using the Distribution of Visible Normals",
 *     EGSR 2014 (the Beckmann visible-slope sampler below, their §4 and appendix).
 *   Heitz, "Sampling the GGX Distribution of Visible Normals", JCGT 7(4), 2018 (the GGX sampler below).
 *   Born & Wolf, "Principles of Optics", §1.5 and §14.2 (dielectric and conductor Fresnel equations). */

#define MF_GGX 0
#define MF_BECKMANN 1

/* Unpolarized Fresnel reflectance of a dielectric interface, cos θ_i ≥ 0 on the incident side and
 * η = η_t/η_i. Snell: sin²θ_t = sin²θ_i/η²; beyond the critical angle (sin²θ_t ≥ 1) total internal
 * reflection, F = 1. r_s = (cos_i − η cos_t)/(cos_i + η cos_t), r_p = (η cos_i − cos_t)/(η cos_i + cos_t). */
INLINE real fresnel_dielectric(real cos_i, real eta) {
    real s2t = (1 - cos_i * cos_i) / (eta * eta);
    if (s2t >= 1) return 1;
    real cos_t = sqrt(fmax((real)0, 1 - s2t));
    real rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    real rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    return (rs * rs + rp * rp) / 2;
}

/* Unpolarized Fresnel reflectance of a conductor of complex index n + ik seen from vacuum (Born & Wolf
 * §14.2, in the a, b form of Heavens). a² + b² = √((n² − k² − sin²θ)² + 4n²k²), a² = (a² + b² + n² − k² − sin²θ)/2,
 * R_s = (a² + b² − 2a cos θ + cos²θ) / (a² + b² + 2a cos θ + cos²θ),
 * R_p = R_s (cos²θ(a² + b²) − 2a cos θ sin²θ + sin⁴θ) / (cos²θ(a² + b²) + 2a cos θ sin²θ + sin⁴θ).
 * At normal incidence F₀ = ((n − 1)² + k²)/((n + 1)² + k²). */
INLINE real fresnel_conductor(real c, real n, real k) {
    c = fmin((real)1, fmax((real)0, c));
    real c2 = c * c, s2 = 1 - c2;
    real t = n * n - k * k - s2;
    real ab2 = sqrt(t * t + 4 * n * n * k * k);
    real a = sqrt(fmax((real)0, (ab2 + t) / 2));
    real rs = (ab2 - 2 * a * c + c2) / (ab2 + 2 * a * c + c2);
    real tp = c2 * ab2 + s2 * s2, up = 2 * a * c * s2;
    real rp = (tp + up > 0) ? rs * (tp - up) / (tp + up) : rs;   /* normal incidence: r_p = r_s */
    return fmax((real)0, (rs + rp) / 2);   /* ≥ 0: at n = 1, k = 0 rounding can leave −1e-9 */
}

/* D(m), normalised so that ∫ D(m) (m·n) dω_m = 1. With unit m, tan²θ_m = (x² + y²)/z², which keeps the
 * peak accurate for α down to 1e-4 in fp32 (no 1 − z² cancellation).
 *   GGX (Walter 2007 eq. 33):     D = α² / (π (x² + y² + α² z²)²)
 *   Beckmann (Walter eq. 25):     D = exp(−tan²θ/α²) / (π α² cos⁴θ) */
INLINE real mf_D(int dist, real alpha, real3 m) {
    if (m.z <= 0) return 0;
    real r2 = m.x * m.x + m.y * m.y, a2 = alpha * alpha, z2 = m.z * m.z;
    if (dist == MF_GGX) {
        real d = r2 + a2 * z2;
        return a2 / ((real)PI * d * d);
    }
    return exp(-r2 / (z2 * a2)) / ((real)PI * a2 * z2 * z2);
}

/* Smith Λ(ω) (Heitz 2014 §5.3): GGX Λ = (−1 + √(1 + α² tan²θ))/2;
 * Beckmann Λ = (erf(a) − 1)/2 + exp(−a²)/(2a√π) with a = 1/(α tan θ), written with erfc for accuracy. */
INLINE real mf_lambda(int dist, real alpha, real3 w) {
    real z2 = w.z * w.z, r2 = w.x * w.x + w.y * w.y;
    if (r2 <= 0) return 0;
    if (z2 <= 0) return REAL_INF;
    if (dist == MF_GGX) {
        real t = alpha * alpha * r2 / z2;
        return t / (1 + sqrt(1 + t)) / 2;   /* = (√(1+t) − 1)/2 without the cancellation at small t */
    }
    real a = fabs(w.z) / (alpha * sqrt(r2));
    if (a > 8) return 0;                     /* < 1e-29: zero in both precisions */
    return (exp(-a * a) / (a * (real)1.7724538509055160273) - erfc(a)) / 2;
}

/* Masking G₁(ω) = 1/(1 + Λ(ω)); height-correlated masking-shadowing G₂ = 1/(1 + Λ(ω_i) + Λ(ω_o))
 * (Heitz 2014 eq. 99). Both directions given in the upper hemisphere. */
INLINE real mf_G1(int dist, real alpha, real3 w) { return 1 / (1 + mf_lambda(dist, alpha, w)); }
INLINE real mf_G2(int dist, real alpha, real3 wi, real3 wo) {
    return 1 / (1 + mf_lambda(dist, alpha, wi) + mf_lambda(dist, alpha, wo));
}

/* The visible-normal density D_ωo(m) = G₁(ω_o) max(0, ω_o·m) D(m) / cos θ_o (Heitz & d'Eon 2014 eq. 2). */
INLINE real mf_pdf_visible(int dist, real alpha, real3 wo, real3 m) {
    real om = dot(wo, m);
    if (om <= 0 || wo.z <= 0) return 0;
    return mf_G1(dist, alpha, wo) * om * mf_D(dist, alpha, m) / wo.z;
}

/* Beckmann visible slopes for α = 1 and an incidence θ (Heitz & d'Eon 2014 §4): the slope x̃ along the
 * incident azimuth has density ∝ (cos θ − x̃ sin θ) e^{−x̃²}/√π on x̃ < cot θ, with CDF
 *   C(x) = cos θ · erfc(−x)/2 + sin θ · e^{−x²}/(2√π),
 * inverted here by Newton's method safeguarded by bisection. The slope ỹ across it is independent with density
 * e^{−ỹ²}/√π, a Gaussian of variance ½, drawn by Box–Muller from (u₂, u₃). */
INLINE real2 beckmann_visible_slopes(real cos_t, real sin_t, real3 u) {
    const real isqpi = (real)0.56418958354775628695;   /* 1/√π */
    real hi = (sin_t > 0) ? fmin((real)6, cos_t / sin_t) : (real)6, lo = -6;
    real cmax = cos_t * erfc(-hi) / 2 + sin_t * exp(-hi * hi) * isqpi / 2;
    real target = u.x * cmax;
    real x = fmin(hi, fmax(lo, (real)0));
    for (int it = 0; it < 40; ++it) {
        real c = cos_t * erfc(-x) / 2 + sin_t * exp(-x * x) * isqpi / 2 - target;
        if (c > 0) hi = x; else lo = x;
        real dc = (cos_t - x * sin_t) * exp(-x * x) * isqpi;
        real xn = (dc > 0) ? x - c / dc : (lo + hi) / 2;
        if (!(xn > lo && xn < hi)) xn = (lo + hi) / 2;      /* Newton left the bracket: bisect */
        if (fabs(xn - x) <= REAL_EPS * fmax((real)1, fabs(x))) { x = xn; break; }
        x = xn;
    }
    real y = sqrt(-log(1 - u.y)) * cos((real)(2 * PI) * u.z);
    return v2(x, y);
}

/* Sample m from D_ωo for ω_o in the upper hemisphere. Both samplers stretch the configuration to α = 1
 * (Heitz & d'Eon 2014 §3: the distributions are stretch invariant), sample there, and unstretch the normal. */
INLINE real3 mf_sample_visible(int dist, real alpha, real3 wo, real3 u) {
    real3 vh = normalize(v3(alpha * wo.x, alpha * wo.y, wo.z));
    if (dist == MF_GGX) {
        /* Heitz 2018, listing 1: a uniform disk point, warped to the projected area of the hemisphere of
         * the stretched visible normals seen from vh, lifted onto it. */
        real lensq = vh.x * vh.x + vh.y * vh.y;
        real3 t1 = lensq > 0 ? mul(v3(-vh.y, vh.x, 0), 1 / sqrt(lensq)) : v3(1, 0, 0);
        real3 t2 = cross(vh, t1);
        real r = sqrt(u.x);
        real2 cs = sincos_turn(u.y);
        real p1 = r * cs.x, p2 = r * cs.y;
        real s = (1 + vh.z) / 2;
        p2 = (1 - s) * sqrt(fmax((real)0, 1 - p1 * p1)) + s * p2;
        real3 nh = add(add(mul(p1, t1), mul(p2, t2)), mul(sqrt(fmax((real)0, 1 - p1 * p1 - p2 * p2)), vh));
        return normalize(v3(alpha * nh.x, alpha * nh.y, fmax((real)0, nh.z)));
    }
    real sin_t = sqrt(vh.x * vh.x + vh.y * vh.y), cos_t = vh.z;
    real2 sl = beckmann_visible_slopes(cos_t, sin_t, u);
    real cp = sin_t > 0 ? vh.x / sin_t : 1, sp = sin_t > 0 ? vh.y / sin_t : 0;
    /* rotate the slopes to the azimuth of vh, unstretch, and turn the slope into a normal: m ∝ (−x, −y, 1) */
    real sx = alpha * (cp * sl.x - sp * sl.y), sy = alpha * (sp * sl.x + cp * sl.y);
    return normalize(v3(-sx, -sy, 1));
}
