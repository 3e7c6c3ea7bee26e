"""Smooth conductor (a Fresnel mirror), the float64 twin of ``mirror.cl``.

Perfect specular reflection ω_i = (−ω_o.x, −ω_o.y, ω_o.z) with weight albedo · F(cos θ_o), F the unpolarized
Fresnel reflectance of the complex index n + ik (microfacet.fresnel_conductor). A delta lobe: no density.
Directional albedo a(μ) = albedo · F(μ).

=========  =======  ============  ====================================================================
name       default  valid range   meaning and source
=========  =======  ============  ====================================================================
albedo     1        [0, 1] RGB    a tint multiplying F (1 for a physical conductor)
eta        1.5      [0.01, 10]    real part n of the complex index (vacuum outside)
k          0        [0, 10]       extinction coefficient k (Born & Wolf §14.2)
=========  =======  ============  ====================================================================
"""

from __future__ import annotations

import numpy as np

from . import _params, microfacet as mf, plans, properties as P

NAME = "mirror"
PARAMS = {"eta": _params.Spec(1.5, 0.01, 10.0, "conductor index n"),
          "k": _params.Spec(0.0, 0.0, 10.0, "conductor extinction k")}
DEPS: tuple[str, ...] = ("microfacet.cl",)
DELTA_FLAG = 1   # BSDF_FLAG_DELTA of bsdf.cl


def _read(material, path):
    return _params.read_all(material, path, PARAMS)


def check(material, path: str) -> None:
    _read(material, path)


def pack(material) -> list[float]:
    return list(_read(material, "material"))


def eval(albedo, params, wi, wo):
    return np.zeros(np.broadcast(np.asarray(wi)[..., 0], np.asarray(wo)[..., 0]).shape + (3,))


def pdf(params, wi, wo):
    return np.zeros(np.broadcast(np.asarray(wi)[..., 0], np.asarray(wo)[..., 0]).shape)


def sample(albedo, params, wo, u):
    """(wi, weight, pdf, flags) for local ω_o (u unused: one delta lobe), as mirror_sample; pdf 1 stands for the
    delta's discrete probability."""
    wo = np.asarray(wo, np.float64)
    wi = wo * np.array([-1.0, -1.0, 1.0])
    F = mf.fresnel_conductor(np.abs(wo[..., 2]), params[0], params[1])
    return (wi, np.asarray(albedo, np.float64) * np.asarray(F)[..., None], np.ones(wo.shape[:-1]),
            np.full(wo.shape[:-1], DELTA_FLAG, np.int32))


def albedo(rho, params, mu):
    return np.asarray(rho, np.float64) * mf.fresnel_conductor(np.abs(np.asarray(mu, np.float64)), params[0],
                                                              params[1])


def properties(c):
    """F through the probe; the weight albedo·F(cos θ_o) of the delta lobe."""
    return [P.fresnel_through_probe(c.p, c.rec, "conductor", c.kw["eta"], c.kw["k"]),
            P.mirror_weight(c.p, c.rec, c.kw["eta"], c.kw["k"])]


PLAN = plans.Plan(configs=(plans.Config({"eta": 0.2, "k": 3.0}), plans.Config({"eta": 1.5, "k": 0.0})),
                  properties=properties, furnace=(plans.Furnace({"eta": 0.2, "k": 3.0}),))
