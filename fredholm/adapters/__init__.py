"""Renderer adapters: one interface, so that any renderer faces the same cases and the same statistics.

An adapter renders an analytic case (a name from analytic_cases.CASES and its parameters) at a sample count and
seed and returns a `Rendered`: per-pixel moments in the tracer's own `Moments` form (n, mean, M2, NaN and Inf
counts per pixel and channel), so that `fredholm.gate.judge` and the report builder treat every renderer alike.
A renderer that reports no variance returns moments with `m2` set to NaN (`Rendered.has_variance` is False); the
statistics then fall back on between-pixel spread where the case allows it, and say so. A renderer that counts
its samples by binary order of magnitude (the reference tracer's RenderResult.tail) returns that histogram as
`Rendered.tail`, from which the judge estimates the tail index (fredholm.tails: the verdict heavy-tailed).

Adapters are named by a spec string `KIND[:ARG]`. `REGISTRY` is the one list of them: each line names the kind,
where its factory is (imported on first use, so that an optional renderer's module costs nothing until asked
for), its spec and a one-line help; `renderer_help()` is the `--renderer` help the CLI shows, generated from it.
`get(spec)` returns an adapter or raises InputError naming the spec and the fix; `Adapter.available()` tells
whether the renderer can run here (and why not).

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

import importlib
from dataclasses import dataclass
from typing import Callable

from reference_renderer.errors import InputError

from .base import (Adapter, NotTranslatable, OutOfTime, Rendered, Request, is_fixed_output, not_translatable, prepare, render,
                   settle)

__all__ = ["Adapter", "Entry", "NotTranslatable", "OutOfTime", "REGISTRY", "ReferenceAdapter", "Rendered", "Request", "get",
           "is_fixed_output", "not_translatable", "prepare", "render", "renderer_help", "settle"]



@dataclass(frozen=True)
class Entry:
    """One renderer of the registry: ``factory`` is ``module:attr``, a module of this package and the callable
    in it that takes the text after the kind's colon (or None) and returns the adapter; ``spec`` the forms the
    kind takes and ``help`` one line on what it is and how to get it (both shown by `--renderer`'s help)."""

    factory: str
    spec: str
    help: str = ""

    def __call__(self, arg: str | None) -> Adapter:
        module, _, attr = self.factory.partition(":")
        return getattr(importlib.import_module(f"{__name__}.{module}"), attr)(arg)

    def describe(self) -> str:
        return self.spec + (f" ({self.help})" if self.help else "")


# the spec's kind -> its entry: one line per adapter
# (a plain factory(arg) -> Adapter, registered at run time by a test or a plugin, is listed as KIND[:ARG])
REGISTRY: dict[str, Entry | Callable[[str | None], Adapter]] = {
    "reference": Entry("reference:from_spec", "reference[:f32|:f64][:nee|:nonee][:rroff]", "this package's tracer"),
    "mitsuba": Entry("mitsuba:MitsubaAdapter", "mitsuba:scalar_rgb|scalar_spectral|llvm_ad_rgb",
                     "Mitsuba 3, `pip install -e '.[mitsuba]'`"),
    "cycles": Entry("cycles:CyclesAdapter", "cycles[:KEY=VALUE...]", "Blender Cycles, `make cycles`"),
    "luxcore": Entry("luxcore:LuxCoreAdapter", "luxcore[:KEY=VALUE...]", "LuxCoreRender, `make luxcore`"),
    "exr": Entry("exr_dir:ExrDirAdapter", "exr:DIR", "a directory of EXR images, one per case"),
    "cmd": Entry("cmd:from_spec", "cmd:NAME|cmd:FILE.toml",
                 "any renderer with a command line, described in --renderers FILE (docs/cmd.md)"),
}


def __getattr__(name: str):
    # the reference tracer's adapter, imported on first use like every other: the registry and the help (which
    # the CLI's parser reads) then cost no import of the cases, the BSDF models or the tracer
    if name == "ReferenceAdapter":
        from .reference import ReferenceAdapter

        return ReferenceAdapter
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def renderer_help() -> str:
    """The `--renderer` help: every registered kind's spec and help line, in registry order."""
    return "comma-separated adapter specs: " + ", ".join(
        e.describe() if isinstance(e, Entry) else f"{kind}[:ARG]" for kind, e in REGISTRY.items())


def get(spec: str) -> Adapter:
    kind, _, arg = spec.partition(":")
    if kind not in REGISTRY:
        raise InputError("--renderer", f"unknown renderer {spec!r}",
                         "use one of " + ", ".join(f"{k}[:ARG]" for k in REGISTRY))
    return REGISTRY[kind](arg or None)
