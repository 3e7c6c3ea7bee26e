"""Renderer adapters: one interface, so that any renderer faces the same cases and the same statistics.

An adapter renders an analytic case (a name from analytic_cases.CASES and its parameters) at a sample count and
seed and returns a `Rendered`: per-pixel moments in the tracer's own `Moments` form (n, mean, M2, NaN and Inf
counts per pixel and channel), so that `fredholm.gate.judge` and the report builder treat every renderer alike.
A renderer that reports no variance returns moments with `m2` set to NaN (`Rendered.has_variance` is False); the
statistics then fall back on between-pixel spread where the case allows it, and say so.

Adapters are named by a spec string: `reference` (this package's tracer), `reference:f64`, and the others the
registry below lists (`mitsuba:VARIANT`, `exr:DIR`). `get(spec)` returns an adapter or raises InputError naming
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

    def __init__(self, precision: str | None = None, device=None, mutant: str | None = None):
        self.precision, self.device, self.mutant = precision, device, mutant
        self.name = "reference" + (f":{precision}" if precision else "")

    def render(self, case: str, params: dict, spp: int, seed: int, precision: str = "f32") -> Rendered:
        import analytic_cases
        from reference_renderer.render import render

        scene = analytic_cases.get(case).scene(**params)
        t = time.perf_counter()
        r = render(scene, spp, seed=seed, precision=self.precision or precision, device=self.device,
                   mutant=self.mutant)
        npix = scene.width * scene.height
        return Rendered(r.moments, r.render_seconds, r.build.seconds,
                        {"renderer": "reference", "device": r.device, "build_options": r.build.options,
                         "precision": r.precision, "samples_per_second": r.samples_per_second,
                         "vertices_per_sample": r.vertices / (npix * spp), "wall_seconds": time.perf_counter() - t})


# spec prefix -> factory(argument or None). Other modules add their adapters here (mitsuba, exr).
REGISTRY: dict[str, Callable[[str | None], Adapter]] = {
    "reference": lambda arg: ReferenceAdapter(arg),
}


def get(spec: str) -> Adapter:
    kind, _, arg = spec.partition(":")
    if kind not in REGISTRY:
        raise InputError("--renderer", f"unknown renderer {spec!r}",
                         "use one of " + ", ".join(f"{k}[:ARG]" for k in REGISTRY))
    if kind == "reference" and arg and arg not in ("f32", "f64"):
        raise InputError("--renderer", f"unknown precision in {spec!r}", "use reference, reference:f32 or "
                         "reference:f64")
    return REGISTRY[kind](arg or None)
