"""The BRDF suite: every registered model through every property that applies, one Holm–Šidák decision.

`run(names, quick, seed, transforms)` returns the decided `properties.Result` list. ``transforms`` plants a
mutant (see mutants.py). Sample counts: quick 1e5 per χ² configuration, full 1e6.
"""

from __future__ import annotations

import numpy as np

from . import (compensated_conductor, conductor, lambert, microfacet as mf, oren_nayar, phong, properties as P,
               rough_dielectric)
from .probe import Probe

FAMILY_ALPHA = 1e-3


def _twin(name, albedo, params):
    """Adapters to the twins' eval/pdf for arrays of directions."""
    if name == "lambert":
        return (lambda wi, wo: lambert.eval(albedo, wi, wo)), (lambda wi, wo: lambert.pdf(wi, wo))
    mod = {"oren_nayar": oren_nayar, "phong": phong, "conductor": conductor, "rough_dielectric": rough_dielectric,
           "compensated_conductor": compensated_conductor}[name]
    return (lambda wi, wo: mod.eval(albedo, params, wi, wo)), (lambda wi, wo: mod.pdf(params, wi, wo))


# (model, parameters, lobe width for the χ² grid or None for an equal-area grid about the normal)
CONFIGS = [
    ("lambert", {}, None),
    ("oren_nayar", {"roughness": 0.0}, None),
    ("oren_nayar", {"roughness": 1.0}, None),
    ("phong", {"exponent": 1.0}, None),
    ("phong", {"exponent": 200.0}, 0.2),
    ("conductor", {"alpha": 1.0, "distribution": 0, "eta": 1.5, "k": 0.0}, None),
    ("conductor", {"alpha": 0.3, "distribution": 0, "eta": 0.2, "k": 3.0}, 0.6),
    ("conductor", {"alpha": 0.05, "distribution": 0, "eta": 10.0, "k": 10.0}, 0.1),
    ("conductor", {"alpha": 1e-3, "distribution": 0, "eta": 1.0, "k": 1.0}, 2e-3),
    ("conductor", {"alpha": 1.0, "distribution": 1, "eta": 1.5, "k": 0.0}, None),
    ("conductor", {"alpha": 0.3, "distribution": 1, "eta": 0.2, "k": 3.0}, 0.6),
    ("conductor", {"alpha": 0.05, "distribution": 1, "eta": 10.0, "k": 10.0}, 0.1),
    ("conductor", {"alpha": 1e-3, "distribution": 1, "eta": 1.0, "k": 1.0}, 2e-3),
    ("dielectric", {"eta": 1.5}, None),
    ("dielectric", {"eta": 10.0}, None),
    ("mirror", {"eta": 0.2, "k": 3.0}, None),
    ("mirror", {"eta": 1.5, "k": 0.0}, None),
    # rough dielectric: χ² over the whole sphere (both lobes at once) on an equal-area grid about the normal;
    # the third entry is its number of bands (= cells per band): 48 × 48 for the narrower lobes of α = 0.1.
    # (A lobe-centred grid cannot serve both lobes: the other one falls near its far pole, in wide cells
    # whose quadrature nodes can miss it.)
    ("rough_dielectric", {"alpha": 1.0, "eta": 1.5}, 24),
    ("rough_dielectric", {"alpha": 0.3, "eta": 1.5}, 24),
    ("rough_dielectric", {"alpha": 0.1, "eta": 2.4}, 48),
    ("rough_dielectric", {"alpha": 0.3, "eta": 1.0}, None),          # no interface: the delta pass-through
    # Kulla–Conty compensated GGX conductor: n = k = 0 is F ≡ 1, the flat white furnace
    ("compensated_conductor", {"alpha": 1.0, "eta": 0.0, "k": 0.0}, None),
    ("compensated_conductor", {"alpha": 0.3, "eta": 0.0, "k": 0.0}, 0.6),
    ("compensated_conductor", {"alpha": 0.6, "eta": 0.2, "k": 3.0}, None),
]
# Extremes of the parameter ranges: finiteness, consistency and twin agreement only.
EXTREME_CONFIGS = [
    ("rough_dielectric", {"alpha": 1e-3, "eta": 10.0}),
    ("rough_dielectric", {"alpha": 1.0, "eta": 1.01}),
    ("compensated_conductor", {"alpha": 1e-4, "eta": 10.0, "k": 10.0}),
    ("compensated_conductor", {"alpha": 1.0, "eta": 0.0, "k": 10.0}),
]
ROUGH_MUS = (1.0, 0.5, 0.05, -0.5, -0.9)   # cos θ_o of the rough dielectric's tests; < 0: from inside
GRID_MUS = (1.0, 0.5, 0.05)                  # cos θ_o of the χ² configurations (0.05: 87°)
ALBEDO_MUS = (1.0, 0.5, 0.1, 1e-3)


def known_albedo(name, albedo, params, mu):
    if name == "lambert":
        return float(albedo)
    if name == "oren_nayar":
        return float(np.ravel(oren_nayar.albedo(albedo, params, mu))[0])
    if name == "phong":
        return float(albedo) if mu == 1.0 else float(phong.albedo(albedo, params, mu))
    if name == "conductor":
        return float(conductor.albedo(albedo, params, mu))
    return None


def model_results(name, kw, width, *, quick=True, seed=0, transforms=None, probe=None, probe64=None,
                  albedo=1.0):
    n_chi = 100000 if quick else 1000000
    n_alb = 100000 if quick else 400000
    p = probe or Probe(name, "f32", transforms=transforms)
    p64 = probe64 or Probe(name, "f64", transforms=transforms)
    rec = p.record(albedo, **kw)
    params = list(rec[4:4 + len(p.params)])
    out = [P.finite_nonnegative(p, rec), P.consistency(p64, rec, seed=seed)]
    rng = np.random.default_rng(seed)
    if name == "dielectric":
        eta = kw["eta"]
        out.append(P.fresnel_through_probe(p, rec, "dielectric", eta))
        for mu in (1.0, 0.5, -0.5, -0.9):
            F = mf.fresnel_dielectric(abs(mu), eta if mu > 0 else 1 / eta)
            out.append(P.lobe_probability(p, rec, mu, float(F), n=n_alb // 4, seed=int(rng.integers(1 << 31))))
        return out
    if name == "mirror":
        out.append(P.fresnel_through_probe(p, rec, "conductor", kw["eta"], kw["k"]))
        out.append(P.mirror_weight(p, rec, kw["eta"], kw["k"]))
        return out
    if name == "rough_dielectric":
        return out + _rough_dielectric(p, p64, rec, kw, width, n_chi, n_alb, rng, seed, albedo)
    if name == "compensated_conductor":
        return out + _compensated(p, p64, rec, kw, width, n_chi, n_alb, rng, seed, albedo)
    out.append(P.reciprocity(p, rec, seed=seed))
    te, tp = _twin(name, rec[1:4], params)
    # fp32 tolerance 1e-4, except Phong: cosⁿα turns the ~1e-7 absolute rounding of cos α into n·1e-7/cos α
    # relative, so the stated tolerance is 1e-4·max(1, n/20).
    # Conductor at α < 0.01: D's peak turns the 1e-7 rounding of h into ~1e-4 relative: stated 1e-3.
    rt = 1e-4 * max(1.0, kw.get("exponent", 0) / 20) if name == "phong" else None
    if name == "conductor" and kw["alpha"] < 0.01:
        rt = 1e-3
    out.append(P.twin_agreement(p, rec, te, tp, seed=seed, rtol=rt))
    out.append(P.twin_agreement(p64, rec, te, tp, seed=seed))
    for mu in ALBEDO_MUS:
        out += P.albedo(p, rec, mu, known_albedo(name, 1.0, params, mu) * albedo, n=n_alb,
                        seed=int(rng.integers(1 << 31)))
    for mu in GRID_MUS:
        wo = P.direction(mu, 0.3)
        grid = P.SphereGrid() if width is None else P.SphereGrid.for_lobe([-wo[0], -wo[1], wo[2]], width)
        out.append(P.chi2_sampling(p, rec, wo, n=n_chi, seed=int(rng.integers(1 << 31)), grid=grid, pdf_probe=p64))
    if name == "conductor":
        out.append(P.fresnel_through_probe(p, p.record(1.0, alpha=1e-4, eta=kw["eta"], k=kw["k"]), "conductor",
                                           kw["eta"], kw["k"]))
        out += P.microfacet_identities(p64, int(kw["distribution"]), kw["alpha"])
    return out


def _chi2_grids(wo, width, axes):
    if width is None:
        return [P.SphereGrid()]
    return [P.SphereGrid.for_lobe(a, width) for a in axes]


def _rough_dielectric(p, p64, rec, kw, width, n_chi, n_alb, rng, seed, albedo):
    """Generalized reciprocity; twin agreement; the power albedo ≤ 1 and = its quadrature; χ² over the whole
    sphere from both sides; η = 1: the exact pass-through."""
    eta = kw["eta"]
    if eta == 1.0:
        return [P.pass_through(p, rec, seed=seed), P.pass_through(p64, rec, seed=seed)]
    params = list(rec[4:])
    # fp32 compares the well-conditioned pairs only (rough_dielectric.well_conditioned: |ω·h| ≥ 0.01 and cos θ_t
    # on the microfacet ≥ 0.05; nearer those edges the inputs' rounding alone moves f by up to ~1e-2), to 1e-3
    # (D at its peak amplifies the rounding of h ∝ ω_o + e ω_i); the fp64 build compares every pair to 1e-9
    wc = lambda wi, wo: rough_dielectric.well_conditioned(params, wi, wo)  # noqa: E731
    out = [P.reciprocity(p, rec, seed=seed, eta=eta, rtol=1e-3, compare=wc),
           P.reciprocity(p64, rec, seed=seed, eta=eta)]
    te, tp = _twin("rough_dielectric", rec[1:4], params)
    out.append(P.twin_agreement(p, rec, te, tp, seed=seed, rtol=1e-3, compare=wc))
    out.append(P.twin_agreement(p64, rec, te, tp, seed=seed))
    for mu in ROUGH_MUS:
        e = eta if mu > 0 else 1 / eta
        known = float(np.ravel(rough_dielectric.power_albedo(1.0, params, mu))[0]) * albedo
        out += P.albedo(p, rec, mu, known, n=n_alb, seed=int(rng.integers(1 << 31)), transmission_scale=e * e)
    for mu in ROUGH_MUS:
        wo = P.direction(abs(mu), 0.3, 1.0 if mu > 0 else -1.0)
        grid = P.SphereGrid(n_bands=width or 24, n_phi=width or 24)
        out.append(P.chi2_sampling(p, rec, wo, n=n_chi, seed=int(rng.integers(1 << 31)), grid=grid, pdf_probe=p64))
    return out


def _compensated(p, p64, rec, kw, width, n_chi, n_alb, rng, seed, albedo):
    """Reciprocity; twin agreement; albedo ≤ 1 and = ρE_F(μ) + F_ms M(μ) (with F = 1: flat 1 within the table's
    bound, `compensated_conductor.bound_at`); χ² of the two-lobe mixture."""
    params = list(rec[4:])
    out = [P.reciprocity(p, rec, seed=seed)]
    te, tp = _twin("compensated_conductor", rec[1:4], params)
    out.append(P.twin_agreement(p, rec, te, tp, seed=seed, rtol=1e-3 if kw["alpha"] < 0.01 else None))
    out.append(P.twin_agreement(p64, rec, te, tp, seed=seed))
    white = kw["eta"] == 0 and kw["k"] == 0 and albedo == 1.0
    for mu in ALBEDO_MUS:
        if white:   # the flat furnace: a(μ) = 1, up to the table's error bound at μ
            b = compensated_conductor.bound_at(kw["alpha"], mu) if mu >= compensated_conductor.MU0 else 1.0
            out += P.albedo(p, rec, mu, 1.0, n=n_alb, seed=int(rng.integers(1 << 31)), tolerance=b, label="_flat")
        else:
            known = float(np.ravel(compensated_conductor.albedo(albedo, params, mu))[0])
            out += P.albedo(p, rec, mu, known, n=n_alb, seed=int(rng.integers(1 << 31)))
    for mu in GRID_MUS:
        wo = P.direction(mu, 0.3)
        for grid in _chi2_grids(wo, width, [[-wo[0], -wo[1], wo[2]]]):
            out.append(P.chi2_sampling(p, rec, wo, n=n_chi, seed=int(rng.integers(1 << 31)), grid=grid,
                                       pdf_probe=p64))
    return out


def extreme_results(name, kw, *, seed=0, probe=None, probe64=None):
    p = probe or Probe(name, "f32")
    p64 = probe64 or Probe(name, "f64")
    rec = p.record(1.0, **kw)
    te, tp = _twin(name, rec[1:4], list(rec[4:]))
    return [P.finite_nonnegative(p, rec), P.finite_nonnegative(p64, rec), P.consistency(p64, rec, seed=seed),
            P.twin_agreement(p64, rec, te, tp, seed=seed)]


def _own_files(name, transforms):
    """The transforms that touch this model's own files (its .cl and its deps): a replacement of lambert.cl
    changes the Lambert probe only, not the others."""
    from . import MODELS

    if not transforms:
        return None
    m = MODELS[name]
    own = {m.cl_file.name, *m.deps}
    return {f: t for f, t in transforms.items() if f in own} or None


def run(names=None, *, quick=True, seed=0, transforms=None, alpha=FAMILY_ALPHA, plots=None):
    """``transforms`` maps a file name of brdfs/ to a function of its text (a planted bug, or a user's own
    version of the model in fredholm's OpenCL interface); each applies to the models that compile that file. ``plots``: a directory for the PNG of each
    failed χ² test (brdfs/plots.py)."""
    res = [P.fresnel_closed_forms()]
    cache = {}
    for name, kw, width in CONFIGS:
        if names and name not in names:
            continue
        if name not in cache:
            tr = _own_files(name, transforms)
            cache[name] = (Probe(name, "f32", transforms=tr), Probe(name, "f64", transforms=tr))
        res += model_results(name, kw, width, quick=quick, seed=seed, probe=cache[name][0], probe64=cache[name][1])
    for name, kw in EXTREME_CONFIGS:
        if names and name not in names:
            continue
        res += extreme_results(name, kw, seed=seed, probe=cache[name][0], probe64=cache[name][1])
    for mfp in {n for n in cache if n == "conductor"}:
        for dist in (0, 1):
            for a in (1e-4, 1e-2, 1.0):
                res += P.microfacet_identities(cache[mfp][1], dist, a)
    res = P.decide(res, alpha)
    if plots is not None:
        from .plots import write_failure_plots

        write_failure_plots(res, plots)
    return res
