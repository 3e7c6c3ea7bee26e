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
- `render(adapter, request)` → `Rendered` (the adapter's `render_request(request)`; `adapter.submit(request)`
  starts one that is collected later, as the gate queues its checks on a cluster);
- `settle(adapters)` before every timed render: each adapter's `settle()`, if it declares one, waits until
  its own background work has stopped (Mitsuba's LLVM thread pool spins on after a render and slows the next).

An adapter whose `fixed_output` is True returns finished images whatever the count asked (`exr:DIR`): it is
asked once, with `spp` None, and its count is read from the moments. `NotTranslatable` (raised by render or
prepare) says the renderer cannot express the case: the row is reported `not translatable` with the reason.
fredholm/runner.py is the one caller that renders and judges a check (for the gate, compare and the plugin).
"""

from __future__ import annotations

from typing import Callable

from reference_renderer.errors import InputError

from . import cycles, exr_dir, luxcore, mitsuba, reference
from .base import (Adapter, NotTranslatable, Rendered, Request, is_fixed_output, not_translatable, prepare, render,
                   settle)
from .reference import ReferenceAdapter

__all__ = ["Adapter", "NotTranslatable", "REGISTRY", "ReferenceAdapter", "Rendered", "Request", "get",
           "is_fixed_output", "not_translatable", "prepare", "render", "settle"]

# spec prefix -> factory(the text after the first colon, or None): one line per adapter
REGISTRY: dict[str, Callable[[str | None], Adapter]] = {
    "reference": reference.from_spec,
    "mitsuba": mitsuba.MitsubaAdapter,
    "exr": exr_dir.ExrDirAdapter,
    "cycles": cycles.CyclesAdapter,
    "luxcore": luxcore.LuxCoreAdapter,
}


def get(spec: str) -> Adapter:
    kind, _, arg = spec.partition(":")
    if kind not in REGISTRY:
        raise InputError("--renderer", f"unknown renderer {spec!r}",
                         "use one of " + ", ".join(f"{k}[:ARG]" for k in REGISTRY))
    return REGISTRY[kind](arg or None)
