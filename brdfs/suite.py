"""The properties of one model at one configuration of its plan (the model's ``PLAN``, brdfs/plans.py): the
undecided `properties.Result` list that the harness's BRDF suite (fredholm/brdf_suite.py) gathers over every
registered model and decides in one Holm–Šidák step-down. Sample counts: quick 1e5 per χ² configuration and
albedo, full 1e6 per χ² configuration and 4e5 per albedo.
"""

from __future__ import annotations

import numpy as np

from reference_renderer import bsdfs

from . import plans, properties as P
from .probe import Probe


def model_results(name, kw, width, *, quick=True, seed=0, transforms=None, probe=None, probe64=None,
                  albedo=1.0):
    """finite_nonnegative and consistency, which apply to every model, then the properties of its plan."""
    p = probe or Probe(name, "f32", transforms=transforms)
    p64 = probe64 or Probe(name, "f64", transforms=transforms)
    rec = p.record(albedo, **kw)
    out = [P.finite_nonnegative(p, rec), P.consistency(p64, rec, seed=seed)]
    case = plans.Case(name, kw, width, p, p64, rec, n_chi=100000 if quick else 1000000,
                      n_alb=100000 if quick else 400000, rng=np.random.default_rng(seed), seed=seed, albedo=albedo)
    return out + bsdfs.get(name).plan.properties(case)


def extreme_results(name, kw, *, seed=0, probe=None, probe64=None):
    """At the extremes of the parameter ranges: finiteness (fp32 and fp64), consistency and twin agreement."""
    p = probe or Probe(name, "f32")
    p64 = probe64 or Probe(name, "f64")
    rec = p.record(1.0, **kw)
    te, tp = plans.twin(bsdfs.get(name).twin, rec[1:4], list(rec[4:]))
    return [P.finite_nonnegative(p, rec), P.finite_nonnegative(p64, rec), P.consistency(p64, rec, seed=seed),
            P.twin_agreement(p64, rec, te, tp, seed=seed)]


def own_files(name, transforms):
    """The transforms that touch this model's own files (its .cl and its deps): a replacement of lambert.cl
    changes the Lambert probe only, not the others."""
    if not transforms:
        return None
    own = {f.name for f in bsdfs.get(name).files()}
    return {f: t for f, t in transforms.items() if f in own} or None
