"""Rough conductor, the float64 twin of ``conductor.cl``.

f(ω_i, ω_o) = albedo · F(ω_o·h) D(h) G₂(ω_i, ω_o) / (4 |cos θ_i| |cos θ_o|) for same-side pairs (two-sided),
D GGX or Beckmann, G₂ the height-correlated Smith masking-shadowing, F the unpolarized Fresnel reflectance of
the complex index n + ik. Sampling: visible normals of ω_o, pdf = G₁(ω_o) D(h)/(4 cos θ_o), weight
albedo · F G₂/G₁ ≤ 1; reflections below the horizon are the lost mass (the single-scattering energy loss).

========  =======  ============  ==========================================================================
name      default  valid range   meaning and source
========  =======  ============  ==========================================================================
albedo    0.5      [0, 1] RGB    a tint multiplying F (1 for a physical conductor)
alpha     0.3      [1e-4, 1]     roughness α (GGX: Walter et al. 2007 eq. 33; Beckmann: eq. 25; α = RMS slope
                                 for Beckmann/√2)
distribution 0     0 or 1        0 GGX (Trowbridge–Reitz), 1 Beckmann
eta       1.5      [0.01, 10]    real part n of the complex index (vacuum outside)
k         0        [0, 10]       extinction coefficient k (Born & Wolf §14.2)
========  =======  ============  ==========================================================================

Known albedo: E(μ) = ∫ F D G₂ (ω_o·h)/cos θ_o dω_h by Gauss–Legendre quadrature over normals split at the
support's edge (`microfacet.single_scatter_albedo`; error ≤ 1e-6 at every μ ∈ (0, 1], α ∈ [1e-4, 1]).
Sources: Cook & Torrance 1982; Walter et al. EGSR 2007; Heitz JCGT 2014; Heitz & d'Eon EGSR 2014;
Heitz JCGT 2018.
"""

from __future__ import annotations

import numpy as np

from . import _params, microfacet as mf, plans, properties as P

NAME = "conductor"
PARAMS = {"alpha": _params.Spec(0.3, 1e-4, 1.0, "microfacet roughness α"),
          "distribution": _params.Spec(0.0, 0, 1, "0 GGX, 1 Beckmann", choices=(0.0, 1.0), kind=int),
          "eta": _params.Spec(1.5, 0.01, 10.0, "conductor index n"),
          "k": _params.Spec(0.0, 0.0, 10.0, "conductor extinction k")}
DEPS: tuple[str, ...] = ("microfacet.cl",)
MICROFACET = True


def _read(material, path):
    return _params.read_all(material, path, PARAMS)


def check(material, path: str) -> None:
    _read(material, path)


def pack(material) -> list[float]:
    return list(_read(material, "material"))


def _flip(wi, wo):
    """Mirror both directions to the upper side when ω_o is below (the model is two-sided)."""
    s = np.where(wo[..., 2] < 0, -1.0, 1.0)
    flip = lambda w: np.stack([w[..., 0], w[..., 1], s * w[..., 2]], -1)  # noqa: E731
    return flip(wi), flip(wo)


def eval(albedo, params, wi, wo):
    alpha, dist, n, k = params
    wi, wo = _flip(np.asarray(wi, np.float64), np.asarray(wo, np.float64))
    same = (wi[..., 2] > 0) & (wo[..., 2] > 0)
    h = wi + wo
    h = h / np.linalg.norm(h, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        v = (mf.fresnel_conductor(np.sum(wo * h, -1), n, k) * mf.D(int(dist), alpha, h)
             * mf.G2(int(dist), alpha, wi, wo) / (4 * wi[..., 2] * wo[..., 2]))
    return np.where(same[..., None], np.asarray(albedo, np.float64) * np.where(same, v, 0)[..., None], 0.0)


def pdf(params, wi, wo):
    alpha, dist = params[0], int(params[1])
    wi, wo = _flip(np.asarray(wi, np.float64), np.asarray(wo, np.float64))
    same = (wi[..., 2] > 0) & (wo[..., 2] > 0)
    h = wi + wo
    h = h / np.linalg.norm(h, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        v = mf.G1(dist, alpha, wo) * mf.D(dist, alpha, h) / (4 * wo[..., 2])
    return np.where(same, v, 0.0)


def albedo(rho, params, mu, fresnel=True):
    """Single-scattering directional albedo E(μ) per channel (with the Fresnel of (n, k) unless fresnel=False),
    to within `microfacet.ERROR_BOUND` = 1e-6. With k = 0 and n < 1 the Fresnel factor has a square-root kink at
    total reflection, ω_o·h = √(1 − n²), which the quadrature takes as a breakpoint."""
    alpha, dist, n, k = params
    F = (lambda c: mf.fresnel_conductor(c, n, k)) if fresnel else (lambda c: np.ones_like(c))
    kink = float(np.sqrt(1 - n * n)) if fresnel and k == 0 and 0 < n < 1 else None
    e = mf.single_scatter_albedo(int(dist), alpha, mu, F, kink=kink)
    return np.asarray(rho, np.float64) * e


def properties(c):
    """The reflection plan (fp32 twin tolerance 1e-3 at α < 0.01: D's peak turns the 1e-7 rounding of h into
    ~1e-4 relative); F through the probe at α = 1e-4; the microfacet identities of the configuration's D."""
    out = plans.reflection(c, known=lambda mu: float(albedo(1.0, c.params, mu)),
                           rtol=1e-3 if c.kw["alpha"] < 0.01 else None)
    out.append(P.fresnel_through_probe(c.p, c.p.record(1.0, alpha=1e-4, eta=c.kw["eta"], k=c.kw["k"]), "conductor",
                                       c.kw["eta"], c.kw["k"]))
    return out + P.microfacet_identities(c.p64, int(c.kw["distribution"]), c.kw["alpha"])


def identities(p64):
    """∫D(m)(m·n)dm = 1 and the weak white furnace of both distributions at α = 1e-4, 1e-2, 1."""
    return [r for dist in (0, 1) for a in (1e-4, 1e-2, 1.0) for r in P.microfacet_identities(p64, dist, a)]


def _config(alpha, dist, eta, k, width=None):
    return plans.Config({"alpha": alpha, "distribution": dist, "eta": eta, "k": k}, width)


PLAN = plans.Plan(
    configs=tuple(_config(a, d, n, k, w) for d in (0, 1)
                  for a, n, k, w in ((1.0, 1.5, 0.0, None), (0.3, 0.2, 3.0, 0.6), (0.05, 10.0, 10.0, 0.1),
                                     (1e-3, 1.0, 1.0, 2e-3))),
    properties=properties, once=identities,
    furnace=(plans.Furnace({"alpha": 0.3, "eta": 0.2, "k": 3}), plans.Furnace({"alpha": 0.3, "distribution": 1})))
