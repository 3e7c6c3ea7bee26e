"""A model's property plan: the configurations the BRDF suite runs it at and the properties that apply to it.

Each twin module declares ``PLAN = Plan(...)``; the suite (brdfs/suite.py) runs every configuration of every
registered model through ``PLAN.properties`` after the two properties that apply to every model
(finite_nonnegative, consistency), then the parameter extremes, then ``PLAN.once`` of each model whose plan has
one, and the harness decides them all in one Holm–Šidák step-down. ``reflection`` is the plan of a reflection-only
model whose directional albedo the twin knows: reciprocity, twin agreement, the albedo at `ALBEDO_MUS` and
χ² sampling at `GRID_MUS`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from . import properties as P

ALBEDO_MUS = (1.0, 0.5, 0.1, 1e-3)
GRID_MUS = (1.0, 0.5, 0.05)   # cos θ_o of the χ² configurations (0.05: 87°)


@dataclass(frozen=True)
class Config:
    """One suite configuration: the parameters and the χ² grid (the lobe width of a grid centred on the mirror
    direction, None for an equal-area grid about the normal; a model's plan may read it otherwise)."""

    params: dict
    width: float | int | None = None


@dataclass
class Case:
    """What a plan's properties read for one configuration: the fp32 and fp64 probes, the packed record, the
    sample counts of the mode, the seed and the configuration's generator (seeds are drawn from it in order)."""

    name: str
    kw: dict
    width: float | int | None
    p: object
    p64: object
    rec: np.ndarray
    n_chi: int
    n_alb: int
    rng: np.random.Generator
    seed: int
    albedo: float

    @property
    def twin(self):
        """The model's twin module (the registry record of the probe)."""
        return self.p.model.twin

    @property
    def params(self) -> list[float]:
        """The model's reals of the record (its twin's ``params``)."""
        return list(self.rec[4:4 + len(self.p.params)])

    def draw(self) -> int:
        return int(self.rng.integers(1 << 31))


@dataclass(frozen=True)
class Furnace:
    """A convex furnace image of the model (tests/test_brdf_probe.py): a sphere of albedo 1 in a constant
    environment shows at most the environment; ``lossless``: exactly it (a(μ) = 1 at every μ)."""

    params: dict
    lossless: bool = False


@dataclass(frozen=True)
class Plan:
    configs: tuple[Config, ...]
    properties: Callable[[Case], list]
    extremes: tuple[dict, ...] = ()      # parameter extremes: finiteness, consistency and twin agreement only
    once: Callable | None = None         # once(p64) -> results, run once per suite with the model's fp64 probe
    furnace: tuple[Furnace, ...] = ()


def twin(twin_module, albedo, params):
    """The twin's eval and pdf as functions of the directions alone."""
    return (lambda wi, wo: twin_module.eval(albedo, params, wi, wo)), (lambda wi, wo: twin_module.pdf(params, wi, wo))


def chi2_grids(wo, width, axes):
    if width is None:
        return [P.SphereGrid()]
    return [P.SphereGrid.for_lobe(a, width) for a in axes]


def reflection(c: Case, known: Callable[[float], float], rtol: float | None = None) -> list:
    """Reciprocity; twin agreement (fp32 to ``rtol``, default the probe's, and fp64); the albedo ≤ 1 and
    = known(μ)·albedo at `ALBEDO_MUS`; χ² sampling at `GRID_MUS` on a grid about the mirror direction."""
    out = [P.reciprocity(c.p, c.rec, seed=c.seed)]
    te, tp = twin(c.twin, c.rec[1:4], c.params)
    out.append(P.twin_agreement(c.p, c.rec, te, tp, seed=c.seed, rtol=rtol))
    out.append(P.twin_agreement(c.p64, c.rec, te, tp, seed=c.seed))
    for mu in ALBEDO_MUS:
        out += P.albedo(c.p, c.rec, mu, known(mu) * c.albedo, n=c.n_alb, seed=c.draw())
    for mu in GRID_MUS:
        wo = P.direction(mu, 0.3)
        grid = P.SphereGrid() if c.width is None else P.SphereGrid.for_lobe([-wo[0], -wo[1], wo[2]], c.width)
        out.append(P.chi2_sampling(c.p, c.rec, wo, n=c.n_chi, seed=c.draw(), grid=grid, pdf_probe=c.p64))
    return out
