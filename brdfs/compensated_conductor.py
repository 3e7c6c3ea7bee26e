"""GGX conductor with Kulla–Conty multiple-scattering compensation, the float64 twin of
``compensated_conductor.cl``.

f = f_ss + F_ms · M(μ_i) M(μ_o) / (π M_avg): f_ss the GGX conductor of ``conductor.py`` (height-correlated G₂,
complex-index Fresnel), M(μ) = 1 − E(μ) the energy the single-scattering lobe loses at F = 1,
M_avg = 2∫M(μ)μ dμ, and F_ms = F_avg² E_avg / (1 − F_avg(1 − E_avg)) per channel with F_avg = albedo · 2∫F(μ)μ dμ
(Kulla & Conty, SIGGRAPH 2017 course "Revisiting Physically Based Shading at Imageworks", slides 18–21).
Sampling: with probability q = M(μ_o) the cosine-weighted hemisphere, else the GGX visible-normal reflection;
pdf = (1 − q) pdf_ss + q cos θ_i/π.

The table (`table(alpha)`): TABLE_SIZE = 48 values of M at μ_j = μ₀ + (1 − μ₀)(j/47)³, μ₀ = 1e-5, each
E(μ_j) by Gauss–Legendre quadrature over microfacet normals (`microfacet.single_scatter_albedo`, error ≤ 1e-6),
clipped to [0, 1]; linear interpolation in μ between nodes, constant below μ₀. M_avg is the exact integral
2∫M_lin(μ)μ dμ of that interpolant (two-point Gauss–Legendre per segment is exact for the quadratic M_lin·μ),
so the compensation lobe returns exactly M_lin(μ_o) of the energy. Error bound of the table: `table` also
evaluates E at every segment midpoint; the bound on |E(μ) − (1 − M_lin(μ))| is 1.5 × (the segment's
|midpoint − interpolant|) + 1e-6 (`bound_at`; `table` returns the largest over μ), where 1e-6 is the
quadrature's own bound (QUAD_ERROR = `microfacet.ERROR_BOUND`, tested at μ = 1, near 1 and grazing against an
adaptive reference in tests/test_quadrature.py). Largest bounds over μ: α = 1: 3e-4, α = 0.3: 3e-4,
α = 0.05: 7e-4, α = 1e-3: 1e-2, α = 1e-4: 2e-2 (the last two at grazing μ < 0.01, where M spikes); at μ ≥ 0.05
all are ≤ 1e-3.

========  =======  ============  ==========================================================================
name      default  valid range   meaning and source
========  =======  ============  ==========================================================================
albedo    1        [0, 1] RGB    a tint multiplying F (and so F_avg)
alpha     0.3      [1e-4, 1]     GGX roughness α (Walter et al. 2007 eq. 33)
eta       0        [0, 10]       real part n of the complex index; n = k = 0 is the ideal reflector F ≡ 1
                                 (r_s = r_p = 1 for a purely imaginary √(η² − sin²θ)): the white furnace
k         0        [0, 10]       extinction coefficient k (Born & Wolf §14.2)
========  =======  ============  ==========================================================================
"""

from __future__ import annotations

import functools

import numpy as np

from . import _params, conductor, microfacet as mf, plans, properties as P

NAME = "compensated_conductor"
PARAMS = {"alpha": _params.Spec(0.3, 1e-4, 1.0, "microfacet roughness α"),
          "eta": _params.Spec(0.0, 0.0, 10.0, "conductor index n"),
          "k": _params.Spec(0.0, 0.0, 10.0, "conductor extinction k")}
DEPS: tuple[str, ...] = ("microfacet.cl", "conductor.cl")
PARAM_SLOTS = {"alpha": 0, "eta": 2, "k": 3}    # record layout: conductor.cl reads p[1] as the distribution
MICROFACET = True
TABLE_SIZE = 48
MU0 = 1e-5
NODES = MU0 + (1 - MU0) * (np.arange(TABLE_SIZE) / (TABLE_SIZE - 1)) ** 3
QUAD_ERROR = mf.ERROR_BOUND


def _read(material, path):
    return tuple(_params.read_all(material, path, PARAMS))


def check(material, path: str) -> None:
    _read(material, path)


def _missing_many(alpha, mus, n_t=64, n_phi=32, fresnel=None):
    """1 − E(μ) for GGX at each μ (F = 1 unless ``fresnel(cos)`` is given): `microfacet.single_scatter_albedo`,
    whose error is ≤ `microfacet.ERROR_BOUND` = 1e-6 at every μ ∈ (0, 1] and α ∈ [1e-4, 1]."""
    F = (lambda c: np.ones_like(c)) if fresnel is None else fresnel
    return np.array([1 - mf.single_scatter_albedo(mf.GGX, alpha, float(mu), F, n_t, n_phi)
                     for mu in np.atleast_1d(mus)])


def _missing(alpha, mu):
    return float(_missing_many(alpha, [mu])[0])


def interp(M, mu):
    """M_lin(μ): linear between the nodes, constant below μ₀ (and above 1)."""
    return np.interp(np.abs(np.asarray(mu, np.float64)), NODES, M)


def average(M) -> float:
    """2∫₀¹ M_lin(μ) μ dμ exactly: the constant piece on [0, μ₀] plus 2-point Gauss–Legendre per segment."""
    a, b = NODES[:-1], NODES[1:]
    g = np.array([-1, 1]) / np.sqrt(3)
    tot = M[0] * MU0 ** 2
    for x in g:
        mu = (a + b) / 2 + (b - a) / 2 * x
        tot += np.sum((b - a) / 2 * 2 * interp(M, mu) * mu)
    return float(tot)


@functools.lru_cache(maxsize=32)
def table(alpha: float):
    """(M at the nodes, M_avg, bound): the table of the missing energy 1 − E(μ) for GGX at α and the bound on
    |E_quadrature(μ) − (1 − M_lin(μ))| over μ ∈ [μ₀, 1] (see the module docstring)."""
    M = np.clip(_missing_many(alpha, NODES), 0.0, 1.0)
    mids = (NODES[:-1] + NODES[1:]) / 2
    dev = np.abs(np.clip(_missing_many(alpha, mids), 0, 1) - interp(M, mids))
    return M, average(M), float(1.5 * dev.max() + QUAD_ERROR)


@functools.lru_cache(maxsize=32)
def _segment_dev(alpha):
    M = table(alpha)[0]
    mids = (NODES[:-1] + NODES[1:]) / 2
    return np.abs(np.clip(_missing_many(alpha, mids), 0, 1) - interp(M, mids))


def bound_at(alpha: float, mu: float) -> float:
    """The table's error bound at μ: 1.5 × the midpoint deviation of μ's segment + QUAD_ERROR."""
    j = int(np.clip(np.searchsorted(NODES, abs(mu)) - 1, 0, TABLE_SIZE - 2))
    return float(1.5 * _segment_dev(float(alpha))[j] + QUAD_ERROR)


@functools.lru_cache(maxsize=64)
def fresnel_average(n: float, k: float) -> float:
    """F_avg = 2∫₀¹ F(μ) μ dμ by 400-node Gauss–Legendre (F smooth in μ: converged to 1e-12)."""
    x, w = np.polynomial.legendre.leggauss(400)
    x, w = (x + 1) / 2, w / 2
    return float(2 * np.sum(w * x * mf.fresnel_conductor(x, n, k)))


def pack(material) -> list[float]:
    alpha, n, k = _read(material, "material")
    M, mavg, _ = table(alpha)
    return [alpha, 0.0, n, k, mavg, fresnel_average(n, k)] + [float(x) for x in M]


def _unpack(params):
    alpha, _, n, k, mavg, favg = params[:6]
    return alpha, n, k, mavg, favg, np.asarray(params[6:6 + TABLE_SIZE], np.float64)


def fms(albedo, mavg, favg):
    fa = np.asarray(albedo, np.float64) * favg
    return fa * fa * (1 - mavg) / (1 - fa * mavg)


def eval(albedo, params, wi, wo):
    alpha, n, k, mavg, favg, M = _unpack(params)
    wi, wo = np.asarray(wi, np.float64), np.asarray(wo, np.float64)
    f = conductor.eval(albedo, [alpha, 0, n, k], wi, wo)
    same = wi[..., 2] * wo[..., 2] > 0
    if mavg > 0:
        ms = interp(M, wi[..., 2]) * interp(M, wo[..., 2]) / (np.pi * mavg)
        f = f + np.where(same, ms, 0.0)[..., None] * fms(albedo, mavg, favg)
    return f


def pdf(params, wi, wo):
    alpha, n, k, mavg, favg, M = _unpack(params)
    wi, wo = np.asarray(wi, np.float64), np.asarray(wo, np.float64)
    q = np.minimum(1.0, interp(M, wo[..., 2]))
    same = wi[..., 2] * wo[..., 2] > 0
    return (1 - q) * conductor.pdf([alpha, 0, n, k], wi, wo) + q * np.where(same, np.abs(wi[..., 2]) / np.pi, 0)


def albedo(rho, params, mu):
    """Directional albedo per channel: ρ E_F(μ) (the single-scattering quadrature with the Fresnel of (n, k))
    + F_ms M_lin(μ) (the compensation lobe's exact albedo). With n = k = 0 and ρ = 1 it is
    E(μ) + M_lin(μ) = 1 to within the table bound."""
    alpha, n, k, mavg, favg, M = _unpack(params)
    # E_F(μ) as conductor.albedo computes it (error ≤ microfacet.ERROR_BOUND = 1e-6)
    ss = float(conductor.albedo(1.0, [alpha, 0.0, n, k], abs(mu)))
    rho = np.asarray(rho, np.float64)
    return rho * ss + fms(rho, mavg, favg) * float(interp(M, abs(mu)))


def properties(c):
    """Reciprocity; twin agreement; albedo ≤ 1 and = ρE_F(μ) + F_ms M(μ) (with F = 1: flat 1 within the table's
    bound, `bound_at`); χ² of the two-lobe mixture."""
    p, p64, rec, kw = c.p, c.p64, c.rec, c.kw
    params = list(rec[4:])
    out = [P.reciprocity(p, rec, seed=c.seed)]
    te, tp = plans.twin(c.twin, rec[1:4], params)
    out.append(P.twin_agreement(p, rec, te, tp, seed=c.seed, rtol=1e-3 if kw["alpha"] < 0.01 else None))
    out.append(P.twin_agreement(p64, rec, te, tp, seed=c.seed))
    white = kw["eta"] == 0 and kw["k"] == 0 and c.albedo == 1.0
    for mu in plans.ALBEDO_MUS:
        if white:   # the flat furnace: a(μ) = 1, up to the table's error bound at μ
            b = bound_at(kw["alpha"], mu) if mu >= MU0 else 1.0
            out += P.albedo(p, rec, mu, 1.0, n=c.n_alb, seed=c.draw(), tolerance=b, label="_flat")
        else:
            known = float(np.ravel(albedo(c.albedo, params, mu))[0])
            out += P.albedo(p, rec, mu, known, n=c.n_alb, seed=c.draw())
    for mu in plans.GRID_MUS:
        wo = P.direction(mu, 0.3)
        for grid in plans.chi2_grids(wo, c.width, [[-wo[0], -wo[1], wo[2]]]):
            out.append(P.chi2_sampling(p, rec, wo, n=c.n_chi, seed=c.draw(), grid=grid, pdf_probe=p64))
    return out


# n = k = 0 is F ≡ 1, the flat white furnace
PLAN = plans.Plan(
    configs=(plans.Config({"alpha": 1.0, "eta": 0.0, "k": 0.0}),
             plans.Config({"alpha": 0.3, "eta": 0.0, "k": 0.0}, 0.6),
             plans.Config({"alpha": 0.6, "eta": 0.2, "k": 3.0})),
    properties=properties,
    extremes=({"alpha": 1e-4, "eta": 10.0, "k": 10.0}, {"alpha": 1.0, "eta": 0.0, "k": 10.0}),
    furnace=(plans.Furnace({"alpha": 0.3, "eta": 0.2, "k": 3.0}),))
