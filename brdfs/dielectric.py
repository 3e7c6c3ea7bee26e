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

from . import _params, microfacet as mf

PARAMS: tuple[str, ...] = ("eta",)
DELTA = True


def check(material, path: str) -> None:
    _params.read(material, path, "eta", 1.5, 1.0, 10.0)


def pack(material) -> list[float]:
    return [_params.read(material, "material", "eta", 1.5, 1.0, 10.0)]


def eval(albedo, params, wi, wo):
    return np.zeros(np.broadcast_shapes(np.shape(wi), np.shape(wo)))


def pdf(params, wi, wo):
    return np.zeros(np.broadcast_shapes(np.shape(wi), np.shape(wo))[:-1])


def sample(albedo, params, wo, u1):
    """(wi, weight, pdf, is_transmission) for local ω_o and uniform u1 (the lobe choice)."""
    wo = np.asarray(wo, np.float64)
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
    return wi, w, np.where(refl, F, 1 - F), ~refl


def albedo(rho, params, mu):
    """Reflection plus refraction weights averaged: F + (1 − F)/η'² per channel, from outside (μ > 0)."""
    eta = params[0] if mu >= 0 else 1 / params[0]
    F = mf.fresnel_dielectric(abs(mu), eta)
    return np.asarray(rho, np.float64) * (F + (1 - F) / eta ** 2)
