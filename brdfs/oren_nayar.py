"""Oren–Nayar rough diffuse reflection in Fujii's form, the float64 twin of ``oren_nayar.cl``.

f = ρ (A + B s/t), s = ω_i·ω_o − cos θ_i cos θ_o, t = 1 if s ≤ 0 else max(cos θ_i, cos θ_o),
A = 1/(π + (π/2 − 2/3)σ), B = σA (Y. Fujii, "A tiny improvement of Oren-Nayar reflectance model", 2012,
https://mimosa-pudica.net/improved-oren-nayar.html; the original model: Oren & Nayar, SIGGRAPH 1994).

=========  =======  ===========  =====================================================================
name       default  valid range  meaning
=========  =======  ===========  =====================================================================
albedo     0.5      [0, 1] RGB   ρ
roughness  0.5      [0, 1] rad   Fujii's σ (0 is Lambert); outside [0, 1] the albedo can exceed ρ
=========  =======  ===========  =====================================================================

Directional albedo in closed form (derived here; the same result as Portsmouth, Kutz & Hill, "EON: A practical
energy-preserving rough diffuse BRDF", JCGT 2025, eq. 6). With s = sin θ_i sin θ_o cos φ, the term s/t
integrates over the cosine-weighted hemisphere to
  G(θ_o) = sin θ_o (θ_o − sin θ_o cos θ_o) + (2/3) tan θ_o (1 − sin³θ_o) − (2/3) sin θ_o
(the half cos φ < 0 gives −(2/3) sin θ_o; the half cos φ > 0 splits at θ_i = θ_o where t changes from cos θ_i
to cos θ_o), so that  E(μ_o) = ρ (π A + B G(θ_o)).  E(0) = ρ and E(1) = ρπA ≤ ρ.
"""

from __future__ import annotations

import numpy as np

from . import _params, plans

NAME = "oren_nayar"
# σ takes the place of the original model's slope-angle deviation: an angle, in radians in the record
PARAMS = {"roughness": _params.Spec(0.5, 0.0, 1.0, "Oren–Nayar σ", unit="rad")}
DEPS: tuple[str, ...] = ()


def check(material, path: str) -> None:
    _params.read_all(material, path, PARAMS)


def pack(material) -> list[float]:
    return _params.read_all(material, "material", PARAMS)


def _AB(params):
    """Fujii's A and B of the record's σ (radians, as packed)."""
    sigma = params[0]
    A = 1 / (np.pi + (np.pi / 2 - 2 / 3) * sigma)
    return A, sigma * A


def eval(albedo, params, wi, wo):
    wi, wo = np.asarray(wi, np.float64), np.asarray(wo, np.float64)
    same = wi[..., 2] * wo[..., 2] > 0
    A, B = _AB(params)
    s = np.sum(wi * wo, -1) - wi[..., 2] * wo[..., 2]
    t = np.where(s > 0, np.maximum(np.abs(wi[..., 2]), np.abs(wo[..., 2])), 1.0)
    v = np.where(same, A + B * s / t, 0.0)
    return np.asarray(albedo, np.float64) * v[..., None]


def pdf(params, wi, wo):
    wi, wo = np.asarray(wi, np.float64), np.asarray(wo, np.float64)
    return np.where(wi[..., 2] * wo[..., 2] > 0, np.abs(wi[..., 2]) / np.pi, 0.0)


def G(mu):
    mu = np.clip(np.asarray(mu, np.float64), 1e-300, 1)
    th = np.arccos(mu)
    s = np.sin(th)
    return s * (th - s * mu) + (2 / 3) * (s / mu) * (1 - s ** 3) - (2 / 3) * s


def albedo(rho, params, mu):
    A, B = _AB(params)
    e = np.pi * A + B * G(mu)
    return np.asarray(rho, np.float64) * np.asarray(e)[..., None] if np.ndim(e) else np.asarray(rho) * float(e)


PLAN = plans.Plan(
    configs=(plans.Config({"roughness": 0.0}), plans.Config({"roughness": 1.0})),
    properties=lambda c: plans.reflection(c, known=lambda mu: float(np.ravel(albedo(1.0, c.params, mu))[0])),
    furnace=(plans.Furnace({"roughness": 1.0}),))
