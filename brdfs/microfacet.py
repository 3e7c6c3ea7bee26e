"""Float64 twin of ``microfacet.cl``: Fresnel equations, GGX and Beckmann distributions, Smith masking, and
the quadratures that give the known single-scattering albedo E(μ) of a microfacet conductor.

Sources: Walter et al., EGSR 2007 (D, Jacobians); Heitz, JCGT 3(2) 2014 (Λ, G₂ height-correlated, the weak
white furnace ∫G₁(ω_o,m) max(0, ω_o·m) D(m) dm = cos θ_o); Heitz & d'Eon, EGSR 2014 (visible normals);
Born & Wolf, Principles of Optics §1.5, §14.2 (Fresnel). The conductor Fresnel here uses complex arithmetic
(r_s = (cos θ − √(η² − sin²θ))/(cos θ + √(η² − sin²θ)), r_p = (η² cos θ − √·)/(η² cos θ + √·), η = n + ik):
a formulation independent of the a, b form the OpenCL code uses, so their agreement checks both.
"""

from __future__ import annotations

import numpy as np
from scipy.special import erfc

GGX, BECKMANN = 0, 1


def fresnel_dielectric(cos_i, eta):
    """Unpolarized reflectance for cos θ_i ≥ 0 on the incident side and η = η_t/η_i (1 beyond critical)."""
    c = np.asarray(cos_i, np.float64)
    eta = np.asarray(eta, np.float64)
    s2t = (1 - c * c) / (eta * eta)
    ct = np.sqrt(np.maximum(0.0, 1 - s2t))
    rs = (c - eta * ct) / (c + eta * ct)
    rp = (eta * c - ct) / (eta * c + ct)
    return np.where(s2t >= 1, 1.0, (rs * rs + rp * rp) / 2)


def fresnel_conductor(cos_i, n, k):
    """Unpolarized reflectance of a conductor of complex index n + ik from vacuum (complex form)."""
    c = np.clip(np.asarray(cos_i, np.float64), 0, 1).astype(np.complex128)
    eta = n + 1j * k
    s = np.sqrt(eta * eta - (1 - c * c))
    with np.errstate(invalid="ignore", divide="ignore"):
        rs = (c - s) / (c + s)
        dp = eta * eta * c + s
        rp = np.where(dp == 0, rs, (eta * eta * c - s) / np.where(dp == 0, 1, dp))   # n = k = 0 at normal incidence
    return ((np.abs(rs) ** 2 + np.abs(rp) ** 2) / 2).real


def conductor_F0(n, k):
    """Normal incidence: ((n − 1)² + k²)/((n + 1)² + k²)."""
    return ((n - 1) ** 2 + k * k) / ((n + 1) ** 2 + k * k)


def dielectric_F0(eta):
    return ((eta - 1) / (eta + 1)) ** 2


def brewster_angle(eta):
    """tan θ_B = η: the p-polarized reflectance vanishes, F = r_s²/2."""
    return np.arctan(eta)


def critical_angle(eta):
    """From the denser side (relative index 1/η, η > 1): sin θ_c = 1/η, beyond it F = 1."""
    return np.arcsin(1 / eta)


def dielectric_hemispherical_average(eta):
    """2∫₀¹ F(μ) μ dμ in closed form for η > 1, light incident from the rarer side. The formula is the classic
    one of Walton (1961, via Stern 1964), quoted e.g. in d'Eon & Irving, "A quantized-diffusion model for
    rendering translucent materials", SIGGRAPH 2011, and Kulla & Conty 2017:
      ½ + (η−1)(3η+1)/(6(η+1)²) + η²(η²−1)²/(η²+1)³ · ln((η−1)/(η+1))
        − 2η³(η²+2η−1)/((η²+1)(η⁴−1)) + 8η⁴(η⁴+1)/((η²+1)(η⁴−1)²) · ln η."""
    e = np.asarray(eta, np.float64)
    e2, e4 = e * e, e ** 4
    return (0.5 + (e - 1) * (3 * e + 1) / (6 * (e + 1) ** 2)
            + e2 * (e2 - 1) ** 2 / (e2 + 1) ** 3 * np.log((e - 1) / (e + 1))
            - 2 * e ** 3 * (e2 + 2 * e - 1) / ((e2 + 1) * (e4 - 1))
            + 8 * e4 * (e4 + 1) / ((e2 + 1) * (e4 - 1) ** 2) * np.log(e))


def D(dist, alpha, m):
    m = np.asarray(m, np.float64)
    x, y, z = m[..., 0], m[..., 1], m[..., 2]
    r2, a2, z2 = x * x + y * y, alpha * alpha, z * z
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        if dist == GGX:
            d = a2 / (np.pi * (r2 + a2 * z2) ** 2)
        else:
            d = np.exp(-r2 / (z2 * a2)) / (np.pi * a2 * z2 * z2)
    return np.where(z > 0, d, 0.0)


def lam(dist, alpha, w):
    w = np.asarray(w, np.float64)
    z2 = w[..., 2] ** 2
    r2 = w[..., 0] ** 2 + w[..., 1] ** 2
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        if dist == GGX:
            t = alpha * alpha * r2 / z2
            out = (np.sqrt(1 + t) - 1) / 2
        else:
            a = np.abs(w[..., 2]) / (alpha * np.sqrt(r2))
            out = (np.exp(-a * a) / (a * np.sqrt(np.pi)) - erfc(a)) / 2
    out = np.where(z2 <= 0, np.inf, out)
    return np.where(r2 <= 0, 0.0, out)


def G1(dist, alpha, w):
    return 1 / (1 + lam(dist, alpha, w))


def G2(dist, alpha, wi, wo):
    return 1 / (1 + lam(dist, alpha, wi) + lam(dist, alpha, wo))


def pdf_visible(dist, alpha, wo, m):
    wo, m = np.asarray(wo, np.float64), np.asarray(m, np.float64)
    om = np.sum(wo * m, -1)
    with np.errstate(divide="ignore", invalid="ignore"):
        v = G1(dist, alpha, wo) * om * D(dist, alpha, m) / wo[..., 2]
    return np.where((om > 0) & (wo[..., 2] > 0), v, 0.0)


def normal_grid(alpha, n_t=256, n_phi=256):
    """Gauss–Legendre nodes and weights (dω) on the upper hemisphere of normals, with θ_m mapped so that
    tan θ_m = α tan(πs/2): the nodes follow the width of the distribution for any α."""
    s, ws = np.polynomial.legendre.leggauss(n_t)
    s, ws = (s + 1) / 2, ws / 2
    p, wp = np.polynomial.legendre.leggauss(n_phi)
    p, wp = np.pi * (p + 1), wp * np.pi
    q = np.tan(np.pi * s / 2)
    th = np.arctan(alpha * q)
    dth = alpha * (np.pi / 2) * (1 + q * q) / (1 + (alpha * q) ** 2)
    TH, PH = np.meshgrid(th, p, indexing="ij")
    W = np.outer(ws * dth * np.sin(th), wp)
    m = np.stack([np.sin(TH) * np.cos(PH), np.sin(TH) * np.sin(PH), np.cos(TH)], -1)
    return m, W


def single_scatter_albedo(dist, alpha, mu, fresnel=lambda c: np.ones_like(c), n_t=256, n_phi=256):
    """E(μ) = ∫ f cos θ_i dω_i of the single-scattering microfacet BRDF (F = 1 unless given), integrated over
    microfacet normals: dω_i = 4 (ω_o·h) dω_h, so E = ∫ F D G₂ (ω_o·h)/cos θ_o dω_h over ω_i·z > 0."""
    mu = float(mu)
    wo = np.array([np.sqrt(max(0.0, 1 - mu * mu)), 0.0, mu])
    m, W = normal_grid(alpha, n_t, n_phi)
    om = m @ wo
    wi = 2 * om[..., None] * m - wo
    ok = (om > 0) & (wi[..., 2] > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        g = np.where(ok, fresnel(np.clip(om, 0, 1)) * D(dist, alpha, m) * G2(dist, alpha, np.where(ok[..., None], wi, wo), wo)
                     * om / mu, 0.0)
    return float(np.sum(g * W))
