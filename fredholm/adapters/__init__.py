"""Renderer adapters: one interface, so that any renderer faces the same cases and the same statistics.

An adapter renders an analytic case (a name from analytic_cases.CASES and its parameters) at a sample count and
seed and returns a `Rendered`: per-pixel moments in the tracer's own `Moments` form (n, mean, M2, NaN and Inf
counts per pixel and channel), so that `fredholm.gate.judge` and the report builder treat every renderer alike.
A renderer that reports no variance returns moments with `m2` set to NaN (`Rendered.has_variance` is False); the
statistics then fall back on between-pixel spread where the case allows it, and say so. A renderer that counts
its samples by binary order of magnitude (the reference tracer's RenderResult.tail) returns that histogram as
`Rendered.tail`, from which the judge estimates the tail index (fredholm.tails: the verdict heavy-tailed).

Adapters are named by a spec string: `reference` (this package's tracer), `reference:f64`, settings of it
(`reference:f32:nee`, `reference:f64:nonee`, `reference:f32:rroff` set the integrator's NEE or roulette on top of
the case's parameters), `mitsuba:VARIANT` (fredholm/adapters/mitsuba.py, optional) and `exr:DIR`
(fredholm/adapters/exr_dir.py). `get(spec)` returns an adapter or raises InputError naming
the spec and the fix; `Adapter.available()` tells whether the renderer can run here (and why not).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from reference_renderer.errors import InputError
from reference_renderer.moments import Moments


@dataclass
class Rendered:
    moments: Moments
    render_seconds: float
    build_seconds: float = 0.0
    info: dict = field(default_factory=dict)   # device, versions, variant, build flags …
    tail: np.ndarray | None = None             # sample-magnitude histogram (fredholm.tails), where counted

    @property
    def has_variance(self) -> bool:
        return bool(np.isfinite(self.moments.m2).all())


class Adapter:
    """Base class. Subclasses set `name` and implement `render`; `available` defaults to True."""

    name = "adapter"

    def available(self) -> tuple[bool, str]:
        return True, ""

    def render(self, case: str, params: dict, spp: int, seed: int, precision: str = "f32") -> Rendered:
        raise NotImplementedError


class ReferenceAdapter(Adapter):
    """The reference tracer (reference_renderer.render) on the selected OpenCL device."""

    SETTINGS = {"nee": ("nee", True), "nonee": ("nee", False), "rroff": ("rr", "off")}

    def __init__(self, precision: str | None = None, device=None, mutant: str | None = None,
                 settings: tuple[str, ...] = ()):
        self.precision, self.device, self.mutant, self.settings = precision, device, mutant, tuple(settings)
        self.name = "reference" + (f":{precision}" if precision else "") + "".join(f":{x}" for x in self.settings)
        if mutant:
            self.name += f"[mutant {mutant}]"

    def render(self, case: str, params: dict, spp: int, seed: int, precision: str = "f32") -> Rendered:
        import analytic_cases
        from reference_renderer.render import render

        scene = analytic_cases.get(case).scene(**params)
        for key in self.settings:
            attr, value = self.SETTINGS[key]
            setattr(scene.integrator, attr, value)
        if scene.integrator.rr == "off" and scene.integrator.max_depth < 0:
            raise InputError("--renderer", f"{self.name}: roulette off on {case} with unbounded depth",
                             "give the case a max_depth, or drop :rroff")
        t = time.perf_counter()
        r = render(scene, spp, seed=seed, precision=self.precision or precision, device=self.device,
                   mutant=self.mutant)
        npix = scene.width * scene.height
        return Rendered(r.moments, r.render_seconds, r.build.seconds,
                        {"renderer": "reference", "device": r.device, "build_options": r.build.options,
                         "precision": r.precision, "samples_per_second": r.samples_per_second,
                         "vertices_per_sample": r.vertices / (npix * spp), "wall_seconds": time.perf_counter() - t},
                        r.tail)


# spec prefix -> factory(argument or None). Other modules add their adapters here (mitsuba, exr).
def _reference(arg: str | None) -> Adapter:
    parts = [x for x in (arg or "").split(":") if x]
    prec = parts.pop(0) if parts and parts[0] in ("f32", "f64") else None
    bad = [x for x in parts if x not in ReferenceAdapter.SETTINGS]
    if bad:
        raise InputError("--renderer", f"unknown reference setting {bad[0]!r}",
                         "use reference[:f32|:f64][:nee|:nonee][:rroff]")
    return ReferenceAdapter(prec, settings=tuple(parts))


def _mitsuba(arg: str | None) -> Adapter:
    from .mitsuba import MitsubaAdapter  # lazy: Mitsuba is optional

    return MitsubaAdapter(arg)


def _exr(arg: str | None) -> Adapter:
    from .exr_dir import ExrDirAdapter

    return ExrDirAdapter(arg)


REGISTRY: dict[str, Callable[[str | None], Adapter]] = {
    "reference": _reference,
    "mitsuba": _mitsuba,
    "exr": _exr,
}


def get(spec: str) -> Adapter:
    kind, _, arg = spec.partition(":")
    if kind not in REGISTRY:
        raise InputError("--renderer", f"unknown renderer {spec!r}",
                         "use one of " + ", ".join(f"{k}[:ARG]" for k in REGISTRY))
    return REGISTRY[kind](arg or None)
