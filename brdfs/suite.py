"""The BRDF suite: every registered model through every property that applies, one Holm–Šidák decision.

`run(names, quick, seed, transforms)` returns the decided `properties.Result` list. ``transforms`` plants a
mutant (see mutants.py). Sample counts: quick 1e5 per χ² configuration, full 1e6.
"""

from __future__ import annotations

import numpy as np

from . import conductor, lambert, microfacet as mf, oren_nayar, phong, properties as P
from .probe import Probe

FAMILY_ALPHA = 1e-3


def _twin(name, albedo, params):
    """Adapters to the twins' eval/pdf for arrays of directions."""
    if name == "lambert":
        return (lambda wi, wo: lambert.eval(albedo, wi, wo)), (lambda wi, wo: lambert.pdf(wi, wo))
    mod = {"oren_nayar": oren_nayar, "phong": phong, "conductor": conductor}[name]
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
]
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


def _own_files(name, transforms):
    """The transforms that touch this model's own files (its .cl and its deps): a replacement of lambert.cl
    changes the Lambert probe only, not the others."""
    from . import MODELS

    if not transforms:
        return None
    m = MODELS[name]
    own = {m.cl_file.name, *m.deps}
    return {f: t for f, t in transforms.items() if f in own} or None


def run(names=None, *, quick=True, seed=0, transforms=None, alpha=FAMILY_ALPHA):
    """``transforms`` maps a file name of brdfs/ to a function of its text (a planted bug, or a user's own
    version of the model in fredholm's OpenCL interface); each applies to the models that compile that file."""
    res = [P.fresnel_closed_forms()]
    cache = {}
    for name, kw, width in CONFIGS:
        if names and name not in names:
            continue
        if name not in cache:
            tr = _own_files(name, transforms)
            cache[name] = (Probe(name, "f32", transforms=tr), Probe(name, "f64", transforms=tr))
        res += model_results(name, kw, width, quick=quick, seed=seed, probe=cache[name][0], probe64=cache[name][1])
    for mfp in {n for n in cache if n == "conductor"}:
        for dist in (0, 1):
            for a in (1e-4, 1e-2, 1.0):
                res += P.microfacet_identities(cache[mfp][1], dist, a)
    return P.decide(res, alpha)
