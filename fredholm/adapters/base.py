"""The adapter interface (see fredholm/adapters/__init__.py for how it is used and which adapters exist)."""

from __future__ import annotations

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


class OutOfTime(Exception):
    """A render stopped at the caller's time cap (Request.deadline); the message says where. The runner judges
    the renders the row finished before it, or reports the row failed when there are none."""


@dataclass(frozen=True)
class Request:
    """One render asked of an adapter. Exactly one of `spp` (sample indices [0, spp)) and `samples` ((a, b):
    the indices [a, b), a batch that merges with its neighbours) is set, or neither for a `fixed_output`
    adapter. `settings` are the plan row's settings for this renderer (a TOML table of --plan), {} by default.
    `deadline` (a time.monotonic() value, or None) is when the row's time cap (--max-seconds) ends: an adapter
    that can stop its renderer there raises OutOfTime (the `cmd:` adapter kills the command); others ignore it."""

    case: str
    params: dict = field(default_factory=dict)
    label: str = ""
    spp: int | None = None
    samples: tuple[int, int] | None = None
    seed: int = 0
    precision: str = "f32"
    settings: dict = field(default_factory=dict)
    deadline: float | None = None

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
    """Base class. Subclasses set `name` and implement `render_request(request)`; `available` defaults to True;
    `prepare(request)` and `settle()` are optional hooks (no-ops here), `submit(request)` starts a render that
    a caller collects later (by default it renders when collected)."""

    name = "adapter"
    fixed_output = False
    # A renderer that gives no per-pixel variance sets R >= 2: each request is then rendered as R independent
    # replicas whose spread gives the variance (fredholm/replicas.py); None: the renderer's own variances.
    replicas: int | None = None
    # True: the adapter renders on a fredholm.cluster.Session set as its `cluster` by a command's --cluster
    runs_on_cluster = False
    cluster = None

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

    def control(self, name: str) -> "Adapter":
        """This renderer under one of `fredholm diagnose`'s renderer controls (fredholm/diagnose.py: rr_off,
        nee_off, mis_off, sampler, f64): the adapter that renders it, or NotTranslatable with the reason where the
        renderer cannot express it. Each adapter declares its own in its `control` (one table there)."""
        raise NotTranslatable(f"{self.name} declares no {name} control (Adapter.control)")

    def render_replicas(self, request: Request, spp: int, seeds: list[int]) -> list[Rendered]:
        """One render of `spp` samples per seed (an adapter that renders them together, as Cycles does in one
        Blender process, overrides this)."""
        return [self.render_request(replace(request, spp=spp, samples=None, seed=s)) for s in seeds]

    def prepare(self, request: Request) -> None:
        """Untimed work before a row's timed renders (build, JIT warm-up)."""

    def settle(self) -> None:
        """Wait until this adapter's background work from its last render has stopped."""

    def render_request(self, request: Request) -> Rendered:
        """One render of `request`: the case's scene at the request's samples, seed and precision."""
        raise NotImplementedError(f"{type(self).__name__} does not implement render_request(request)")

    def submit(self, request: Request) -> "Submitted":
        """Start the render of `request` and return its handle (`result()`, `cancel()`), so that a caller can
        queue many renders before it collects the first (the reference tracer on a Dask cluster does). The
        default renders when the result is first asked for."""
        return Submitted(lambda: self.render_request(request))


class Submitted:
    """A render started by `Adapter.submit`: ``result()`` gives its Rendered (computed once), ``cancel()``
    drops it if it has not run."""

    def __init__(self, compute, cancel=None):
        self._compute, self._cancel, self._done = compute, cancel, None

    def result(self) -> Rendered:
        if self._done is None:
            self._done = self._compute()
        return self._done

    def cancel(self) -> None:
        if self._cancel is not None:
            self._cancel()
        self._compute = None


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
