"""Lambertian reflection, the float64 twin of ``lambert.cl``.

f(ω_i, ω_o) = ρ/π when ω_i and ω_o lie on the same side of the surface (two-sided), 0 otherwise.
Sampling: cosine-weighted hemisphere on the side of ω_o (Malley's method: a uniform point on the unit disk by
the polar map r = √u₁, φ = 2πu₂, lifted to the hemisphere), pdf = |cos θ_i|/π, so the sample weight
f |cos θ_i| / pdf is exactly ρ. Directional albedo: a(μ) = ρ for every μ.

========  =======  ============  ================================================================
name      default  valid range   meaning
========  =======  ============  ================================================================
albedo    0.5      [0, 1] RGB    ρ (no other parameters)
========  =======  ============  ================================================================
"""

from __future__ import annotations

import numpy as np

from . import plans

NAME = "lambert"
PARAMS: dict = {}   # nothing beyond albedo
DEPS: tuple[str, ...] = ()


def check(material, path: str) -> None:  # nothing beyond albedo, which the scene checks
    return None


def pack(material) -> list[float]:
    return []


def eval(albedo, params, wi, wo):
    """f(ω_i, ω_o) for arrays of local directions (..., 3); returns (..., 3) RGB."""
    wi, wo = np.asarray(wi, np.float64), np.asarray(wo, np.float64)
    same = (wi[..., 2] * wo[..., 2]) > 0
    return np.where(same[..., None], np.asarray(albedo, np.float64) / np.pi, 0.0)


def pdf(params, wi, wo):
    wi, wo = np.asarray(wi, np.float64), np.asarray(wo, np.float64)
    same = (wi[..., 2] * wo[..., 2]) > 0
    return np.where(same, np.abs(wi[..., 2]) / np.pi, 0.0)


def polar_disk(u1, u2):
    """Uniform point on the unit disk: r = √u₁, φ = 2πu₂ (as warp.cl)."""
    r, phi = np.sqrt(np.asarray(u1, np.float64)), 2 * np.pi * np.asarray(u2, np.float64)
    return r * np.cos(phi), r * np.sin(phi)


def sample(albedo, params, wo, u):
    """(wi, weight, pdf, flags) for local ω_o and uniform numbers u (..., 3), as lambert_sample."""
    u = np.asarray(u, np.float64)
    x, y = polar_disk(u[..., 0], u[..., 1])
    z = np.sqrt(1.0 - u[..., 0])  # r² = u1 (as warp.cl)
    z = np.where(np.asarray(wo)[..., 2] < 0, -z, z)
    wi = np.stack([x, y, z], axis=-1)
    p = np.abs(z) / np.pi
    w = np.broadcast_to(np.asarray(albedo, np.float64), wi.shape)
    return wi, np.where((p > 0)[..., None], w, 0.0), p, np.zeros(p.shape, np.int32)


def albedo(rho, params, mu):
    """Directional albedo a(μ) = ∫ f |cos θ_i| dω_i = ρ."""
    return np.broadcast_to(np.asarray(rho, np.float64), np.shape(mu) + np.shape(rho))


PLAN = plans.Plan(configs=(plans.Config({}),),
                  properties=lambda c: plans.reflection(c, known=lambda mu: 1.0),
                  furnace=(plans.Furnace({}, lossless=True),))
