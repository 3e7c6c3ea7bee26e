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

Known albedo: E(1) = ρ in closed form (∫ (n+2)/(2π) cosⁿθ cos θ dω = 1); for other μ, in a frame around the
mirror direction the integral over the azimuth is closed-form and the rest is a one-dimensional Gauss–Legendre
quadrature of an analytic integrand (`albedo`, error < 1e-12).
"""

from __future__ import annotations

import numpy as np

from . import _params, plans

NAME = "phong"
PARAMS = {"exponent": _params.Spec(20.0, 0.0, 10000.0, "Phong exponent")}
DEPS: tuple[str, ...] = ()


def check(material, path: str) -> None:
    _params.read_all(material, path, PARAMS)


def pack(material) -> list[float]:
    return _params.read_all(material, "material", PARAMS)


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


def albedo(rho, params, mu, n_a=16, n_phi=None):
    """E(μ) = ∫ f cos θ_i dω_i (cos θ_o = μ ∈ (0, 1]), error < 1e-12 for exponents in [0, 10000] (tested against
    an adaptive reference at μ = 1, 1 − 1e-6 and grazing μ, tests/test_quadrature.py).

    In a frame around the mirror direction r = (−sin θ_o, 0, μ), with c = cos α and ψ the azimuth about r
    (dω_i = dc dψ), cos θ_i = cμ + √(1 − c²) sin θ_o cos ψ: the lobe (n + 2)/(2π) cⁿ is clipped at the horizon
    where cos ψ < −cμ/(√(1 − c²) sin θ_o). For c ≥ sin θ_o the cone of half-angle α lies above the horizon and
    the ψ-integral of cos θ_i is 2πcμ; below, over |ψ| < ψ_m = arccos(−cμ/(√(1 − c²) sin θ_o)) it is
    2(cμψ_m + √(sin²θ_o − c²)) (using (1 − c²)sin²θ_o − c²μ² = sin²θ_o − c²). Hence, exactly,
      E = μ(1 − sin^{n+2}θ_o) + (n + 2)/π ∫₀^{sin θ_o} cⁿ (cμ ψ_m(c) + √(sin²θ_o − c²)) dc,
    and with c = sin θ_o sin τ the last integrand is analytic in τ ∈ [0, π/2] (ψ_m → π like √(sin θ_o − c) ∝
    π/2 − τ): Gauss–Legendre in τ, n_a nodes on each of 80 pieces graded geometrically towards both ends (for cⁿ
    at τ = 0 with non-integer n, and its peak within ~1/√n of π/2 for large n), converged to rounding (no
    two-dimensional grid for the horizon's kink to cut through). ``n_phi`` is unused (kept for callers)."""
    n = float(params[0])
    mu = float(mu)
    so = np.sqrt(max(0.0, 1 - mu * mu))
    # τ ∈ [0, π/2] in pieces graded geometrically towards both ends: cⁿ ∝ sinⁿτ is not analytic at τ = 0 for
    # non-integer n and peaks within ~1/√n of π/2 for large n; n_a nodes per piece
    g = 2.0 ** -np.arange(1, 41)
    edges = np.pi / 2 * np.unique(np.concatenate([[0.0, 1.0], g, 1 - g]))
    x, w = np.polynomial.legendre.leggauss(n_a)
    h = np.diff(edges)[:, None] / 2
    tau, wt = ((edges[:-1, None] + h) + h * x).ravel(), (h * w).ravel()
    c = so * np.sin(tau)
    dc = so * np.cos(tau)
    with np.errstate(invalid="ignore", divide="ignore"):
        arg = np.where(c < 1, -c * mu / (np.sqrt(np.maximum(1 - c * c, 1e-300)) * so), -1.0)
    psi = np.arccos(np.clip(arg, -1, 1))
    low = (n + 2) / np.pi * np.sum(wt * dc * c ** n * (c * mu * psi + so * np.cos(tau))) if so > 0 else 0.0
    e = mu * (1 - so ** (n + 2)) + low
    return np.asarray(rho, np.float64) * e


def properties(c):
    """The reflection plan; E(1) = 1 in closed form. fp32 tolerance 1e-4·max(1, n/20): cosⁿα turns the ~1e-7
    absolute rounding of cos α into n·1e-7/cos α relative."""
    known = lambda mu: 1.0 if mu == 1.0 else float(albedo(1.0, c.params, mu))  # noqa: E731
    return plans.reflection(c, known, rtol=1e-4 * max(1.0, c.kw.get("exponent", 0) / 20))


PLAN = plans.Plan(configs=(plans.Config({"exponent": 1.0}), plans.Config({"exponent": 200.0}, 0.2)),
                  properties=properties, furnace=(plans.Furnace({"exponent": 20}),))
