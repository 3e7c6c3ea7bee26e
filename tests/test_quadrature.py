"""The float64 twins' albedo quadratures (the bsdf_furnace gate's expected values and the compensated conductor's
table) meet their stated error bound at normal incidence, next to it and at grazing incidence.

The reference is independent of the rules under test: scalar re-implementations of D, Λ and the Fresnel factors
(math/cmath, not the twins' numpy code), integrated by nested adaptive Gauss–Kronrod (scipy.integrate.quad) in
plain polar angles — no substitution, no closed-form edges of the support: the integrands carry their own
indicators and the adaptive rule bisects down to the kinks. Its own accuracy (~1e-9 to 2e-7 where the kinks
are worst) is far below the 1e-6 under test.
"""

from __future__ import annotations

import cmath
import math
import warnings

import numpy as np
import pytest
from scipy import integrate

from brdfs import compensated_conductor as cc, conductor, microfacet as mf, oren_nayar, phong, rough_dielectric as rd

BOUND = mf.ERROR_BOUND                 # 1e-6: what bsdf_furnace.py and compensated_conductor.py state
MU_LOW = math.sqrt(0.02 ** 2 - 0.013 ** 2)   # the furnace's lowest probe on the sphere (probes sit at y = 0.013)
MUS = (1.0, 1 - 1e-6, MU_LOW, 1e-3)


def _D(dist, a, c):
    if c <= 0:
        return 0.0
    t2 = (1 - c * c) / (c * c)
    if dist == mf.GGX:
        return 1 / (math.pi * a * a * c ** 4 * (1 + t2 / (a * a)) ** 2)
    return math.exp(-t2 / (a * a)) / (math.pi * a * a * c ** 4)


def _lam(dist, a, z):
    z = abs(z)
    if z >= 1:
        return 0.0
    if dist == mf.GGX:
        return (math.sqrt(1 + a * a * (1 - z * z) / (z * z)) - 1) / 2
    x = z / (a * math.sqrt(1 - z * z))
    return (math.exp(-x * x) / (x * math.sqrt(math.pi)) - math.erfc(x)) / 2


def _f_conductor(c, n, k):
    eta = complex(n, k)
    s = cmath.sqrt(eta * eta - (1 - c * c))
    rs = (c - s) / (c + s)
    dp = eta * eta * c + s
    rp = rs if dp == 0 else (eta * eta * c - s) / dp
    return (abs(rs) ** 2 + abs(rp) ** 2) / 2


def _f_dielectric(c, e):
    s2 = (1 - c * c) / (e * e)
    if s2 >= 1:
        return 1.0
    ct = math.sqrt(1 - s2)
    rs, rp = (c - e * ct) / (c + e * ct), (e * c - ct) / (e * c + ct)
    return (rs * rs + rp * rp) / 2


def _adaptive(g, a, eps=1e-11):
    """2 ∫₀^π ∫₀^{π/2} g(θ, φ) dθ dφ, adaptively; hints at multiples of α for the peak of D only."""
    hints = [x for x in (a, 3 * a, 10 * a, 30 * a, 100 * a) if x < 1.5]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", integrate.IntegrationWarning)
        inner = lambda ph: integrate.quad(g, 0, math.pi / 2, args=(ph,), points=hints,  # noqa: E731
                                          epsabs=eps, epsrel=eps, limit=400)[0]
        return 2 * integrate.quad(inner, 0, math.pi, points=[math.pi / 2], epsabs=10 * eps, epsrel=10 * eps,
                                  limit=400)[0]


def ref_conductor(dist, a, mu, F):
    """E(μ) = ∫ F D G₂ (ω_o·m)/μ dω_m over the normals whose mirror direction leaves above the horizon."""
    so, lo = math.sqrt(max(0.0, 1 - mu * mu)), _lam(dist, a, mu)

    def g(th, ph):
        st = math.sin(th)
        mx, mz = st * math.cos(ph), math.cos(th)
        om = so * mx + mu * mz
        wiz = 2 * om * mz - mu
        if om <= 0 or wiz <= 0:
            return 0.0
        return F(om) * _D(dist, a, mz) / (1 + _lam(dist, a, wiz) + lo) * om / mu * st
    return _adaptive(g, a)


def ref_rough_dielectric(a, mu, eta, separable=False):
    """The radiance albedo ∫ D_ωo(m) [F G₂/G₁ (reflected) + (1 − F) G₂/(G₁ e²) (refracted)] dω_m; `separable`:
    with G = G₁(ω)G₁(ω_o) for G₂ (Mitsuba's roughdielectric), so G/G₁(ω_o) = 1/(1 + Λ(ω))."""
    e = eta if mu > 0 else 1 / eta
    mu = abs(mu)
    so, lo = math.sqrt(max(0.0, 1 - mu * mu)), _lam(mf.GGX, a, mu)
    # G/G₁(ω_o) of the reflected or refracted ω, from its Λ: G₂/G₁ = (1 + Λ_o)/(1 + Λ + Λ_o), or 1/(1 + Λ)
    weight = (lambda lam: 1 / (1 + lam)) if separable else (lambda lam: (1 + lo) / (1 + lam + lo))  # noqa: E731

    def g(th, ph):
        st = math.sin(th)
        mx, my, mz = st * math.cos(ph), st * math.sin(ph), math.cos(th)
        om = so * mx + mu * mz
        if om <= 0:
            return 0.0
        F, v = _f_dielectric(om, e), 0.0
        wrz = 2 * om * mz - mu
        if wrz > 0:
            v += F * weight(_lam(mf.GGX, a, wrz))
        ct2 = 1 - (1 - om * om) / (e * e)
        if ct2 > 0:
            k = om / e - math.sqrt(ct2)
            tx, ty, tz = -so / e + k * mx, k * my, -mu / e + k * mz
            tz /= math.sqrt(tx * tx + ty * ty + tz * tz)
            if tz < 0:
                v += (1 - F) * weight(_lam(mf.GGX, a, tz)) / (e * e)
        return om * _D(mf.GGX, a, mz) / mu / (1 + lo) * st * v
    return _adaptive(g, a)


def ref_phong(n, mu):
    """∫ (n + 2)/(2π) max(0, cos α)ⁿ cos θ_i dω_i over the hemisphere, in polar angles about the normal, with
    breakpoints at the mirror direction and where cos α = 0 (the lobe's edge: a jump for n = 0)."""
    so = math.sqrt(1 - mu * mu)
    th_r, w = math.acos(mu), min(0.5, 6 / math.sqrt(n + 1))

    def g(th, ph):
        wx, wz = math.sin(th) * math.cos(ph), math.cos(th)
        ca = 2 * wz * mu - (wx * so + wz * mu)
        return 0.0 if ca <= 0 else (n + 2) / (2 * math.pi) * ca ** n * wz * math.sin(th)

    def points(ph):
        c = so * math.cos(ph)
        edge = [math.atan2(mu, c)] if c > 0 and math.atan2(mu, c) < math.pi / 2 else []
        return [p for p in (th_r - w, th_r - w / 4, th_r, th_r + w / 4, th_r + w) if 0 < p < math.pi / 2] + edge
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", integrate.IntegrationWarning)
        inner = lambda ph: integrate.quad(g, 0, math.pi / 2, args=(ph,), points=points(ph),  # noqa: E731
                                          epsabs=1e-12, epsrel=1e-12, limit=400)[0]
        return 2 * integrate.quad(inner, 0, math.pi, points=[math.pi - w, math.pi - w / 4], epsabs=1e-11,
                                  epsrel=1e-11, limit=400)[0]


# (distribution, α, n, k): the gate's conductors (GGX α = 0.3 n = 1.5; Beckmann α = 0.05 gold-like; GGX α = 1e-4),
# the compensated conductor's (GGX α = 1 with F ≡ 1, the table; α = 0.6 gold-like, E_F) and the hardest of the
# old rule (Beckmann α = 1: off by 4e-5 at μ = 1)
CONDUCTORS = [(0, 0.3, 1.5, 0.0), (1, 0.05, 0.2, 3.0), (0, 1e-4, 1.5, 0.0), (0, 1.0, 0.0, 0.0),
              (0, 0.6, 0.2, 3.0), (1, 1.0, 0.0, 0.0)]


@pytest.mark.parametrize("dist,alpha,n,k", CONDUCTORS)
def test_conductor_albedo_meets_bound(dist, alpha, n, k):
    for mu in MUS:
        ref = ref_conductor(dist, alpha, mu, lambda c: _f_conductor(c, n, k))
        got = float(conductor.albedo(1.0, [alpha, float(dist), n, k], mu))
        assert abs(got - ref) <= BOUND, (mu, got, ref)


def test_conductor_total_reflection_kink_meets_bound():
    """k = 0, n < 1: the conductor's Fresnel factor has a square-root kink at ω_o·h = √(1 − n²)."""
    for mu in (1.0, 0.5, MU_LOW):
        ref = ref_conductor(0, 0.3, mu, lambda c: _f_conductor(c, 0.5, 0.0))
        assert abs(float(conductor.albedo(1.0, [0.3, 0.0, 0.5, 0.0], mu)) - ref) <= BOUND, mu


@pytest.mark.parametrize("alpha", [1.0, 0.3])
def test_compensated_table_quadrature_meets_bound(alpha):
    """The table's 1 − E(μ) (F ≡ 1) at its first node μ₀ = 1e-5, near 1 and at 1; the table adds QUAD_ERROR."""
    assert cc.QUAD_ERROR == BOUND
    for mu in (1.0, 1 - 1e-6, cc.MU0):
        ref = 1 - ref_conductor(0, alpha, mu, lambda c: 1.0)
        assert abs(float(cc._missing_many(alpha, [mu])[0]) - ref) <= BOUND, mu


# from inside at μ = −0.5 (past the critical angle, where total internal reflection opens a window of θ
# on part of the azimuths) the adaptive reference takes ~10 s: those run in `make test-all`
SLOW = pytest.mark.slow


@pytest.mark.parametrize("alpha,mus", [
    (0.3, (1.0, 1 - 1e-6, 0.02, -0.02, -(1 - 1e-6), -1.0)),   # the gate's disk: ±μ_j from 0.02 to 1
    (1e-3, (1.0, 0.02, -0.02, -1.0)),
    (1.0, (1.0, 0.02, -0.02, -1.0)),
    pytest.param(0.3, (-0.5,), marks=SLOW),
    pytest.param(1.0, (-0.5,), marks=SLOW),
])
def test_rough_dielectric_albedo_meets_bound(alpha, mus):
    for mu in mus:
        ref = ref_rough_dielectric(alpha, mu, 1.5)
        got = float(np.ravel(rd.albedo(1.0, [alpha, 1.5], mu))[0])
        assert abs(got - ref) <= BOUND, (mu, got, ref)


# Mitsuba's roughdielectric (separable G; fredholm/adapters/mitsuba_models.py): the same rule with G₂ swapped, at the
# disk furnace's ends (grazing from both sides, normal) and inside the window of total internal reflection
# (μ = −0.5, slow like ours). Measured against the reference: ≤ 2e-8 at these μ, 7e-8 at μ = −0.673.
@pytest.mark.parametrize("alpha,mus", [
    (0.3, (1.0, 0.02, -0.02, -1.0)),
    (1e-3, (0.02, -0.02)),
    pytest.param(1.0, (0.02, -0.02), marks=SLOW),
    pytest.param(0.3, (-0.5,), marks=SLOW),
])
def test_mitsuba_rough_dielectric_albedo_meets_bound(alpha, mus):
    from fredholm.adapters import mitsuba_models as mt

    for mu in mus:
        ref = ref_rough_dielectric(alpha, mu, 1.5, separable=True)
        got = mt.roughdielectric_albedo(alpha, 1.5, mu)
        assert abs(got - ref) <= BOUND, (mu, got, ref)


@pytest.mark.parametrize("n", [20.0, 0.0, 0.5, 10000.0])
def test_phong_albedo_meets_bound(n):
    for mu in MUS:
        assert abs(float(phong.albedo(1.0, [n], mu)) - ref_phong(n, mu)) <= BOUND, mu


def test_oren_nayar_closed_form_at_the_ends():
    """Fujii's closed form against adaptive quadrature of the twin's formula at μ = 1, near 1 and grazing."""
    s = 0.5
    A, B = 1 / (math.pi + (math.pi / 2 - 2 / 3) * s), s / (math.pi + (math.pi / 2 - 2 / 3) * s)
    for mu in MUS:
        so = math.sqrt(1 - mu * mu)

        def g(th, ph):
            ci, si = math.cos(th), math.sin(th)
            sv = si * so * math.cos(ph)
            return (A + B * (sv / max(ci, mu) if sv > 0 else sv)) * ci * si
        inner = lambda ph: integrate.quad(g, 0, math.pi / 2, args=(ph,), points=[math.acos(mu)],  # noqa: E731
                                          epsabs=1e-12, epsrel=1e-12)[0]
        ref = 2 * integrate.quad(inner, 0, math.pi, points=[math.pi / 2], epsabs=1e-11, epsrel=1e-11)[0]
        assert abs(float(np.ravel(oren_nayar.albedo(1.0, [s], mu))[0]) - ref) <= BOUND, mu
