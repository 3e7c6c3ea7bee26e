"""Smooth dielectric interface, the float64 twin of ``dielectric.cl``.

Delta reflection with probability F and delta refraction with probability 1 − F, F the unpolarized Fresnel
reflectance (`microfacet.fresnel_dielectric`, 1 under total internal reflection). Weight 1 for reflection and
1/η'² for refraction into the side of ω_i from the side of ω_o (η' = η_i-side over η_o-side: the radiance
scaling of Veach 1997 §5.2), times albedo. Flags: BSDF_FLAG_DELTA, and BSDF_FLAG_TRANSMISSION for refraction.

========  =======  ============  ================================================================
name      default  valid range   meaning
========  =======  ============  ================================================================
albedo    1        [0, 1] RGB    a tint multiplying both lobes (1 for a clear dielectric)
eta       1.5      [1, 10]       index inside (z < 0) over outside (Born & Wolf §1.5)
========  =======  ============  ================================================================
"""

from __future__ import annotations

import numpy as np

from . import _params, microfacet as mf, plans, properties as P

NAME = "dielectric"
PARAMS = {"eta": _params.Spec(1.5, 1.0, 10.0, "dielectric index η (vacuum outside)")}
DEPS: tuple[str, ...] = ("microfacet.cl",)
DELTA_FLAG, TRANSMISSION_FLAG = 1, 2   # BSDF_FLAG_DELTA, BSDF_FLAG_TRANSMISSION of bsdf.cl


def check(material, path: str) -> None:
    _params.read_all(material, path, PARAMS)


def pack(material) -> list[float]:
    return _params.read_all(material, "material", PARAMS)


def eval(albedo, params, wi, wo):
    return np.zeros(np.broadcast_shapes(np.shape(wi), np.shape(wo)))


def pdf(params, wi, wo):
    return np.zeros(np.broadcast_shapes(np.shape(wi), np.shape(wo))[:-1])


def sample(albedo, params, wo, u):
    """(wi, weight, pdf, flags) for local ω_o and uniform numbers u (..., 3), as dielectric_sample: u.x chooses
    the lobe; flags DELTA, and TRANSMISSION for a refraction."""
    wo = np.asarray(wo, np.float64)
    u1 = np.asarray(u, np.float64)[..., 0]
    eta = np.where(wo[..., 2] >= 0, params[0], 1 / params[0])
    co = np.abs(wo[..., 2])
    F = mf.fresnel_dielectric(co, eta)
    refl = np.asarray(u1) < F
    ct = np.sqrt(np.maximum(0, 1 - (1 - co * co) / (eta * eta)))
    sg = np.where(wo[..., 2] >= 0, 1.0, -1.0)
    wt = np.stack([-wo[..., 0] / eta, -wo[..., 1] / eta, -sg * ct], -1)
    wt /= np.linalg.norm(wt, axis=-1, keepdims=True)
    wr = wo * [-1, -1, 1]
    wi = np.where(refl[..., None], wr, wt)
    w = np.where(refl, 1.0, 1 / (eta * eta))[..., None] * np.asarray(albedo, np.float64)
    return wi, w, np.where(refl, F, 1 - F), np.where(refl, DELTA_FLAG, DELTA_FLAG | TRANSMISSION_FLAG).astype(np.int32)


def albedo(rho, params, mu):
    """Reflection plus refraction weights averaged: F + (1 − F)/η'² per channel, from outside (μ > 0)."""
    eta = params[0] if mu >= 0 else 1 / params[0]
    F = mf.fresnel_dielectric(abs(mu), eta)
    return np.asarray(rho, np.float64) * (F + (1 - F) / eta ** 2)


def properties(c):
    """F through the probe; the reflected fraction of the delta lobes Binomial(N, F) from both sides."""
    eta = c.kw["eta"]
    out = [P.fresnel_through_probe(c.p, c.rec, "dielectric", eta)]
    for mu in (1.0, 0.5, -0.5, -0.9):
        F = mf.fresnel_dielectric(abs(mu), eta if mu > 0 else 1 / eta)
        out.append(P.lobe_probability(c.p, c.rec, mu, float(F), n=c.n_alb // 4, seed=c.draw()))
    return out


PLAN = plans.Plan(configs=(plans.Config({"eta": 1.5}), plans.Config({"eta": 10.0})), properties=properties,
                  furnace=(plans.Furnace({"eta": 1.5}, lossless=True),))
