"""The adapter interface (see fredholm/adapters/__init__.py for how it is used and which adapters exist)."""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field, replace

import numpy as np

from reference_renderer.moments import Moments


@dataclass
class Rendered:
    moments: Moments
    render_seconds: float
    build_seconds: float = 0.0
    info: dict = field(default_factory=dict)   # device, versions, variant, build flags …
    tail: np.ndarray | None = None             # sample-magnitude histogram (fredholm.tails), where counted
    dof: np.ndarray | None = None              # degrees of freedom of each variance, where estimated (replicas)

    @property
    def has_variance(self) -> bool:
        return bool(np.isfinite(self.moments.m2).all())


class NotTranslatable(Exception):
    """The renderer has no equivalent for something the case's scene uses; the message says what."""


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
    # A renderer that gives no per-pixel variance sets R >= 2: each request is then rendered as R independent
    # replicas whose spread gives the variance (fredholm/replicas.py); None: the renderer's own variances.
    replicas: int | None = None

    def available(self) -> tuple[bool, str]:
        return True, ""

    def translate(self, case: str, params: dict):
        """The renderer's own description of the case (its scene file or job), raising NotTranslatable where it
        cannot express the case; None for a renderer that takes the case's scene as it is (fredholm coverage)."""
        return None

    def model_definition(self, case: str, params: dict) -> str | None:
        """Which model definition the renderer is judged against where it differs from the case's closed form
        (Mitsuba's rough conductor with separable Smith G, say); None: the case's own."""
        return None

    def expected(self, case: str, params: dict) -> np.ndarray | None:
        """The expected image under `model_definition` (float64, the case's shape); None: the case's closed form."""
        return None

    def render_replicas(self, request: Request, spp: int, seeds: list[int]) -> list[Rendered]:
        """One render of `spp` samples per seed (an adapter that renders them together, as Cycles does in one
        Blender process, overrides this)."""
        return [self.render_request(replace(request, spp=spp, samples=None, seed=s)) for s in seeds]

    def prepare(self, request: Request) -> None:
        """Untimed work before a row's timed renders (build, JIT warm-up)."""

    def settle(self) -> None:
        """Wait until this adapter's background work from its last render has stopped."""

    def render_request(self, request: Request) -> Rendered:
        """The default for an adapter written against the older call render(case, params, spp, seed,
        precision[, label=]): a sample range other than [0, n) cannot be asked of it."""
        if type(self).render is Adapter.render:
            raise NotImplementedError(f"{type(self).__name__} implements neither render_request nor render")
        if request.samples is not None and request.samples[0] != 0:
            raise NotImplementedError(f"{self.name} renders [0, spp) only, not the sample range {request.samples}")
        args = (request.case, dict(request.params), request.count or 0, request.seed, request.precision)
        takes_label = "label" in inspect.signature(self.render).parameters
        return self.render(*args, label=request.label) if takes_label and request.label else self.render(*args)

    def render(self, case: str, params: dict, spp: int | None, seed: int, precision: str = "f32",
               label: str | None = None) -> Rendered:
        """The older call, kept for callers written against it: one Request of spp samples."""
        if type(self).render_request is Adapter.render_request:
            raise NotImplementedError(f"{type(self).__name__} implements neither render_request nor render")
        spp = None if self.fixed_output else spp
        return self.render_request(Request(case, dict(params), label or "", spp, None, seed, precision))


def render(ad: Adapter, req: Request) -> Rendered:
    """Render `req` on an adapter (its render_request)."""
    return ad.render_request(req)


def prepare(ad: Adapter, req: Request) -> None:
    ad.prepare(req)


def settle(ads) -> None:
    """Each adapter's settle(), once per adapter."""
    seen = set()
    for ad in ads:
        if id(ad) not in seen:
            seen.add(id(ad))
            ad.settle()


def is_fixed_output(ad: Adapter) -> bool:
    return bool(ad.fixed_output)


def not_translatable(exc: BaseException) -> bool:
    return isinstance(exc, NotTranslatable)
