"""Normalized Phong reflection (Lafortune & Willems 1994), the float64 twin of ``phong.cl``.

f = ρ (n + 2)/(2π) cosⁿα for same-side pairs, cos α = max(0, 2 cos θ_i cos θ_o − ω_i·ω_o) (the angle between
ω_i and the mirror direction of ω_o). Sampling the lobe around the mirror direction, pdf (n + 1)/(2π) cosⁿα on
the side of ω_o, 0 elsewhere; the part of the lobe below the horizon is lost mass.
E. Lafortune and Y. Willems, "Using the modified Phong reflectance model for physically based rendering",
Report CW197, Dept. of Computer Science, K.U. Leuven, 1994; Lewis, "Making shaders more physically plausible",
Computer Graphics Forum 13(2), 1994 (the (n + 2)/(2π) normalization).

========  =======  ============  ================================================================
name      default  valid range   meaning
========  =======  ============  ================================================================
albedo    0.5      [0, 1] RGB    ρ: the directional albedo at normal incidence (exactly)
exponent  20       [0, 10000]    Phong exponent n
========  =======  ============  ================================================================

Known albedo: E(1) = ρ in closed form (∫ (n+2)/(2π) cosⁿθ cos θ dω = 1); for other μ, float64 Gauss–Legendre
quadrature of this twin in a frame around the mirror direction (`albedo`), where the clipped lobe is smooth.
"""

from __future__ import annotations

import numpy as np

from . import _params

PARAMS: tuple[str, ...] = ("exponent",)


def check(material, path: str) -> None:
    _params.read(material, path, "exponent", 20.0, 0.0, 10000.0)


def pack(material) -> list[float]:
    return [_params.read(material, "material", "exponent", 20.0, 0.0, 10000.0)]


def cos_alpha(wi, wo):
    return 2 * wi[..., 2] * wo[..., 2] - np.sum(wi * wo, -1)


def eval(albedo, params, wi, wo):
    n = params[0]
    wi, wo = np.asarray(wi, np.float64), np.asarray(wo, np.float64)
    ca = cos_alpha(wi, wo)
    ok = (wi[..., 2] * wo[..., 2] > 0) & (ca > 0)
    v = np.where(ok, (n + 2) / (2 * np.pi) * np.maximum(ca, 0) ** n, 0.0)
    return np.asarray(albedo, np.float64) * v[..., None]


def pdf(params, wi, wo):
    n = params[0]
    wi, wo = np.asarray(wi, np.float64), np.asarray(wo, np.float64)
    ca = cos_alpha(wi, wo)
    ok = (wi[..., 2] * wo[..., 2] > 0) & (ca > 0)
    return np.where(ok, (n + 1) / (2 * np.pi) * np.maximum(ca, 0) ** n, 0.0)


def albedo(rho, params, mu, n_a=400, n_phi=400):
    """E(μ) = ∫ f cos θ_i dω_i, by quadrature in (α, φ) around the mirror direction r of ω_o, with cos α
    nodes concentrated where cosⁿα lives (c = 1 − (1 − x)^{...} substitution via t = (1 − cos α) scaled)."""
    n = params[0]
    mu = float(mu)
    wo = np.array([np.sqrt(max(0.0, 1 - mu * mu)), 0.0, mu])
    r = np.array([-wo[0], 0.0, mu])
    # c = cos α = (1 − s)^{1/(n+1)} maps s ∈ (0,1) to the lobe with dc = (1/(n+1)) (1−s)^{1/(n+1)−1} ds:
    # the integrand (n+2)/(2π) cⁿ · cos θ_i dc dφ becomes smooth in s.
    x, wx = np.polynomial.legendre.leggauss(n_a)
    s, ws = (x + 1) / 2, wx / 2
    c = (1 - s) ** (1 / (n + 1))
    jac = (1 / (n + 1)) * (1 - s) ** (1 / (n + 1) - 1)
    p, wp = np.polynomial.legendre.leggauss(n_phi)
    p, wp = np.pi * (p + 1), wp * np.pi
    C, P = np.meshgrid(c, p, indexing="ij")
    S = np.sqrt(np.maximum(0, 1 - C * C))
    # frame around r: t1 in the plane of incidence, t2 = y
    t1 = np.array([r[2], 0.0, -r[0]])
    wi = (S * np.cos(P))[..., None] * t1 + (S * np.sin(P))[..., None] * np.array([0, 1.0, 0]) + C[..., None] * r
    cz = np.maximum(wi[..., 2], 0)
    g = (n + 2) / (2 * np.pi) * C ** n * cz
    e = float(np.sum(g * np.outer(ws * jac, wp)))
    return np.asarray(rho, np.float64) * e
