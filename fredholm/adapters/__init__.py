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

The interface. A caller (compare, the pytest plugin, bench) asks for one render with one `Request`: the case,
its parameters, the row's label, the samples (`spp`, the indices [0, spp), or `samples` = (a, b), the indices
[a, b) of a batch), the seed, the precision and the plan row's settings for this renderer. It calls, through
the module functions below and never by the adapter's type:

- `prepare(adapter, request)` once per row before its timed renders (compile, JIT warm-up, load the scene:
  whatever must not be counted as render time; the adapter's `prepare(request)`, if it declares one);
- `render(adapter, request)` → `Rendered` (the adapter's `render_request(request)`, or, for adapters written
  against the older call, `render(case, params, spp, seed, precision)`, with `label=` where it takes one);
- `settle(adapters)` before every timed render: each adapter's `settle()`, if it declares one, waits until
  its own background work has stopped (Mitsuba's LLVM thread pool spins on after a render and slows the next).

An adapter whose `fixed_output` is True returns finished images whatever the count asked (`exr:DIR`): it is
asked once, with `spp` None, and its count is read from the moments. `NotTranslatable` (raised by render or
prepare) says the renderer cannot express the case: the row is reported `not translatable` with the reason.
The older call `adapter.render(case, params, spp, seed, precision)` keeps working on every adapter here.
"""

from __future__ import annotations

import inspect
import time
from dataclasses import dataclass, field
from typing import Any, Callable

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


class NotTranslatable(Exception):
    """The renderer has no equivalent for something the case's scene uses; the message says what."""


# exception types that mean "not translatable" (adapter modules with their own class add it here)
NOT_TRANSLATABLE: list[type] = [NotTranslatable]


@dataclass(frozen=True)
class Request:
    """One render asked of an adapter. Exactly one of `spp` (sample indices [0, spp)) and `samples` ((a, b):
    the indices [a, b), a batch that merges with its neighbours) is set, or neither for a `fixed_output`
    adapter. `settings` are the plan row's settings for this renderer (a TOML table of --plan), {} by default."""

    case: str
    params: dict = field(default_factory=dict)
    label: str = ""
    spp: int | None = None
    samples: tuple[int, int] | None = None
    seed: int = 0
    precision: str = "f32"
    settings: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.spp is not None and self.samples is not None:
            raise ValueError("Request: give spp or samples, not both")
        if self.samples is not None and not (0 <= self.samples[0] < self.samples[1]):
            raise ValueError(f"Request: samples {self.samples} is not a range a < b")

    @property
    def count(self) -> int | None:
        """The number of samples per pixel asked (None: whatever the adapter has)."""
        if self.samples is not None:
            return self.samples[1] - self.samples[0]
        return self.spp

    @property
    def sample_range(self) -> tuple[int, int] | None:
        return self.samples if self.samples is not None else ((0, self.spp) if self.spp is not None else None)


class Adapter:
    """Base class. Subclasses set `name` and implement `render_request(request)` (or, the older style,
    `render(case, params, spp, seed, precision)`); `available` defaults to True; `prepare(request)` and
    `settle()` are optional hooks (no-ops here)."""

    name = "adapter"
    fixed_output = False

    def available(self) -> tuple[bool, str]:
        return True, ""

    def prepare(self, request: Request) -> None:
        """Untimed work before a row's timed renders (build, JIT warm-up)."""

    def settle(self) -> None:
        """Wait until this adapter's background work from its last render has stopped."""

    def render_request(self, request: Request) -> Rendered:
        if type(self).render is Adapter.render:
            raise NotImplementedError(f"{type(self).__name__} implements neither render_request nor render")
        return _legacy_call(self, request)

    def render(self, case: str, params: dict, spp: int | None, seed: int, precision: str = "f32",
               label: str | None = None) -> Rendered:
        """The older call, kept for callers written against it: one Request of spp samples."""
        if type(self).render_request is Adapter.render_request:
            raise NotImplementedError(f"{type(self).__name__} implements neither render_request nor render")
        spp = None if self.fixed_output else spp
        return self.render_request(Request(case, dict(params), label or "", spp, None, seed, precision))


def _legacy_call(ad, req: Request) -> Rendered:
    """An adapter written against render(case, params, spp, seed, precision[, label=]): a sample range other
    than [0, n) cannot be asked of it."""
    if req.samples is not None and req.samples[0] != 0:
        raise NotImplementedError(f"{getattr(ad, 'name', type(ad).__name__)} renders [0, spp) only, "
                                  f"not the sample range {req.samples}")
    try:
        takes_label = "label" in inspect.signature(ad.render).parameters
    except (TypeError, ValueError):
        takes_label = False
    args = (req.case, dict(req.params), req.count or 0, req.seed, req.precision)
    return ad.render(*args, label=req.label) if takes_label and req.label else ad.render(*args)


def render(ad: Any, req: Request) -> Rendered:
    """Render `req` on any adapter: its render_request, or the older render call."""
    f = getattr(ad, "render_request", None)
    return f(req) if callable(f) else _legacy_call(ad, req)


def prepare(ad: Any, req: Request) -> None:
    f = getattr(ad, "prepare", None)
    if callable(f):
        f(req)


def settle(ads) -> None:
    """Each adapter's settle() hook, once per adapter (adapters without one are skipped)."""
    seen = set()
    for ad in ads:
        if id(ad) in seen:
            continue
        seen.add(id(ad))
        f = getattr(ad, "settle", None)
        if callable(f):
            f()


def is_fixed_output(ad: Any) -> bool:
    return bool(getattr(ad, "fixed_output", False))


def not_translatable(exc: BaseException) -> bool:
    return isinstance(exc, tuple(NOT_TRANSLATABLE))


class ReferenceAdapter(Adapter):
    """The reference tracer (reference_renderer.render) on the selected OpenCL device."""

    SETTINGS = {"nee": ("nee", True), "nonee": ("nee", False), "rroff": ("rr", "off")}

    def __init__(self, precision: str | None = None, device=None, mutant: str | None = None,
                 settings: tuple[str, ...] = ()):
        self.precision, self.device, self.mutant, self.settings = precision, device, mutant, tuple(settings)
        self.name = "reference" + (f":{precision}" if precision else "") + "".join(f":{x}" for x in self.settings)
        if mutant:
            self.name += f"[mutant {mutant}]"

    def render_request(self, req: Request) -> Rendered:
        import analytic_cases
        from reference_renderer.render import render

        case = req.case
        scene = analytic_cases.get(case).scene(**req.params)
        for key in self.settings:
            attr, value = self.SETTINGS[key]
            setattr(scene.integrator, attr, value)
        if scene.integrator.rr == "off" and scene.integrator.max_depth < 0:
            raise InputError("--renderer", f"{self.name}: roulette off on {case} with unbounded depth",
                             "give the case a max_depth, or drop :rroff")
        if req.sample_range is None:
            raise InputError("--spp", f"{self.name} needs a sample count", "give the request spp or samples")
        t = time.perf_counter()
        r = render(scene, samples=req.sample_range, seed=req.seed, precision=self.precision or req.precision,
                   device=self.device, mutant=self.mutant)
        npix = scene.width * scene.height
        n = req.count
        return Rendered(r.moments, r.render_seconds, r.build.seconds,
                        {"renderer": "reference", "device": r.device, "build_options": r.build.options,
                         "precision": r.precision, "samples_per_second": r.samples_per_second,
                         "vertices_per_sample": r.vertices / (npix * n), "wall_seconds": time.perf_counter() - t},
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
    from . import mitsuba  # lazy: Mitsuba is optional

    ad = mitsuba.MitsubaAdapter(arg)
    nt = getattr(mitsuba, "NotTranslatable", NotTranslatable)
    if nt not in NOT_TRANSLATABLE:
        NOT_TRANSLATABLE.append(nt)
    if "render_request" not in type(ad).__dict__:
        _bridge_mitsuba(ad, mitsuba)
    return ad


def _bridge_mitsuba(ad, mitsuba) -> None:
    """Until fredholm/adapters/mitsuba.py takes a Request: its JIT variants warm up inside render (warmup=True,
    counted as build time) and its settle() is the module's wait for the LLVM thread pool."""
    warm = ad.variant.startswith("llvm")

    def render_request(req: Request) -> Rendered:
        if req.samples is not None and req.samples[0] != 0:
            raise NotImplementedError(f"{ad.name} renders [0, spp) only, not the sample range {req.samples}")
        return ad.render(req.case, dict(req.params), req.count, req.seed, req.precision, warmup=warm)

    ad.render_request = render_request
    ad.settle = mitsuba.settle


def _cycles(arg: str | None) -> Adapter:
    from .cycles import CyclesAdapter  # lazy: its Blender environment is optional

    return CyclesAdapter(arg)


def _exr(arg: str | None) -> Adapter:
    from .exr_dir import ExrDirAdapter

    return ExrDirAdapter(arg)


REGISTRY: dict[str, Callable[[str | None], Adapter]] = {
    "reference": _reference,
    "mitsuba": _mitsuba,
    "exr": _exr,
    "cycles": _cycles,
}


def get(spec: str) -> Adapter:
    kind, _, arg = spec.partition(":")
    if kind not in REGISTRY:
        raise InputError("--renderer", f"unknown renderer {spec!r}",
                         "use one of " + ", ".join(f"{k}[:ARG]" for k in REGISTRY))
    return REGISTRY[kind](arg or None)
