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

from . import _params, microfacet as mf

PARAMS: tuple[str, ...] = ("eta", "k")


def _read(material, path):
    return (_params.read(material, path, "eta", 1.5, 0.01, 10.0), _params.read(material, path, "k", 0.0, 0.0, 10.0))


def check(material, path: str) -> None:
    _read(material, path)


def pack(material) -> list[float]:
    return list(_read(material, "material"))


def eval(albedo, params, wi, wo):
    return np.zeros(np.broadcast(np.asarray(wi)[..., 0], np.asarray(wo)[..., 0]).shape + (3,))


def pdf(params, wi, wo):
    return np.zeros(np.broadcast(np.asarray(wi)[..., 0], np.asarray(wo)[..., 0]).shape)


def sample(albedo, params, wo):
    wo = np.asarray(wo, np.float64)
    wi = wo * np.array([-1.0, -1.0, 1.0])
    F = mf.fresnel_conductor(np.abs(wo[..., 2]), params[0], params[1])
    return wi, np.asarray(albedo, np.float64) * np.asarray(F)[..., None], np.ones(wo.shape[:-1])


def albedo(rho, params, mu):
    return np.asarray(rho, np.float64) * mf.fresnel_conductor(np.abs(np.asarray(mu, np.float64)), params[0],
                                                              params[1])
