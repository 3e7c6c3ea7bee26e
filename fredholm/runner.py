"""One runner: a check rendered on a renderer's adapter and judged, for the gate (`fredholm check`), compare
(`fredholm compare`, `fredholm report`) and the pytest plugin alike.

A check (fredholm.gate.Check: a label, a case, its parameters, a precision and a sample count) is rendered
through the adapter interface (fredholm.adapters: `prepare` once before the first render, `settle` of every
adapter of the run before each, `submit`) as a series of renders, the j-th at the seed
``check_seed(seed, label, j)`` (fredholm.gate.check_seed), and its last render is judged by fredholm.gate.judge
at the caller's per-test level. `Options` say how:

- ``counts``: the series (default: the check's own count alone). With ``detect`` (a relative bias) the first
  count is a pilot whose detectable bias chooses the count that reaches the target (`choose_budget`, capped by
  ``max_seconds``, which also shrinks the series when the renders run slower than the pilot did), the series
  then ending at it;
- ``halves``: each render is the two independent halves [0, n/2) and [n/2, n) at one seed, merged exactly; their
  disagreement is the check's variance-calibration term (the gate). Otherwise the term is the residuals' spread
  against the renderer's own per-pixel variances (fredholm.calibration), where it gives them;
- ``model``: (adapter, check, rendered) → (the model definition, the expected image, whether it is the case's
  own closed form): an outside renderer's own definition of a model (compare.model_of). Without it, the case's
  closed form;
- ``metrics``: the image metrics of each render against the expected image ("all": fredholm.metrics.all_metrics;
  "rmse": the RMSE and the efficiency; None: none);
- ``settings``: the plan row's settings for this renderer (Request.settings).

An adapter that asks for replicas (its `replicas`: a renderer without per-pixel variance) renders R independent
ones per count, pooled (fredholm/replicas.py); a `fixed_output` adapter (exr:DIR) is asked once and its count
read from its moments. A renderer without variances is judged on the between-pixel spread of its residuals;
its sample-magnitude histogram (Rendered.tail), where it counts one, gives the tail index.

`queue` submits a check's first render without waiting for it, so that a caller can queue every check before it
judges the first (the gate on a Dask cluster); `run` takes it as ``first``. The result (`Outcome`) carries the
status (ok, not translatable, failed, skipped: the renderer is not available here), the judge's Result, the
last Rendered and one point per render: its count, seed, seconds, NaN and Inf counts and metrics.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Callable

import numpy as np

import analytic_cases
from reference_renderer.errors import InputError

from . import metrics as image_metrics
from . import replicas
from .adapters.base import (Adapter, OutOfTime, Rendered, Request, Submitted, is_fixed_output, not_translatable,
                            prepare, settle)
from .stats import ROUNDING, detection_floor

if TYPE_CHECKING:   # the gate imports this module; its names are imported where they are used
    from .gate.checks import Check
    from .gate.judging import Result


STEP = 4          # geometric ratio of the error-against-time series below a --detect budget
STEPS = 2         # counts below the budget (n/16, n/4), above the pilot
MAX_SPP = 1 << 30
# samples beyond the pilot's estimate: its σ has a relative error of about 1/√(2·pixels·n0) (1 % for 1024 pixels
# at 16 spp) and more for skewed samples; 10 % more samples put the expected reach 5 % below the target
MARGIN = 1.1


def choose_budget(n0: int, mdb0: float, seconds0: float | None, target: float, floor: float,
                  max_seconds: float | None) -> dict:
    """The sample count at which a row reaches the detectable relative bias `target`, from a pilot of n0
    samples per pixel whose detectable bias is mdb0. The judge's σ is the Monte Carlo standard error, ∝ 1/√n,
    in quadrature with the rounding floor (floor = (z_{1−α/2} + z_{0.9})·ROUNDING, relative), so

        mdb(n)² = (mdb0² − floor²)·n0/n + floor²   and   n = n0·(mdb0² − floor²)/(target² − floor²),

    times MARGIN for the pilot's own error.

    `max_seconds` caps the row's renders (the series n/16, n/4, n after the pilot: 1.3125 n samples) at the
    pilot's speed seconds0/n0. Returns the count, the series, what it is expected to reach and why it stops."""
    out = {"target": target, "pilot_spp": n0, "pilot_min_detectable_bias": mdb0, "pilot_seconds": seconds0,
           "max_seconds": max_seconds, "capped": False, "reason": ""}
    if not (math.isfinite(mdb0) and mdb0 > 0):
        out.update(spp=n0, counts=[n0], projected=mdb0, reason="the pilot gave no finite standard error")
        return out
    var0 = max(mdb0 * mdb0 - floor * floor, 0.0)
    if target <= floor * 1.0000001:
        n = MAX_SPP
        out["reason"] = f"the target is below the rounding floor {100 * floor:.3g} % of the precision"
    elif var0 == 0.0:
        n = n0
    else:
        n = max(n0, math.ceil(MARGIN * n0 * var0 / (target * target - floor * floor) - 1e-6))  # not 1 ulp up
    n = min(n, MAX_SPP)
    per = sum(STEP ** -k for k in range(STEPS + 1))
    if max_seconds is not None and seconds0 and seconds0 > 0:
        spp_per_s = n0 / seconds0
        left = max_seconds - seconds0
        n_cap = int(left * spp_per_s / per) if left > 0 else n0
        if n_cap < n:
            out["capped"] = True
            n = max(n0, n_cap)
    elif max_seconds is not None:
        out["reason"] = "the pilot gave no timing: the time cap could not be applied"
    counts = sorted({n // STEP ** k for k in range(STEPS, -1, -1) if n // STEP ** k > n0} | {n0})
    projected = math.sqrt(var0 * n0 / n + floor * floor)
    out.update(spp=n, counts=counts, projected=projected)
    return out


def _recap(run: "Outcome", counts: tuple, j: int, cap: float) -> tuple:
    """The counts after the j-th, shrunk by one factor so that they fit the time the cap leaves at the speed
    of the j-th render (the pilot's speed, from a small render, is only a first guess: launch overheads)."""
    used = sum(p["render_seconds"] or 0.0 for p in run.points)
    speed = run.points[-1]["spp"] / run.points[-1]["render_seconds"]
    rest = counts[j + 1:]
    need = sum(rest) / speed
    left = cap - used
    if need <= left:
        return counts
    f = max(left, 0.0) / need
    new = [int(c * f) for c in rest]
    new = [c for c in new if c > counts[j]]
    b = run.budget
    b["capped"] = True
    b["spp"] = new[-1] if new else counts[j]
    b["counts"] = list(counts[:j + 1]) + new
    return tuple(b["counts"])


class BadRender(Exception):
    """An adapter's return that is not a render of the check: not a Rendered, or not the case's resolution."""


@dataclass(frozen=True)
class Options:
    """How a check is rendered and judged (the module's docstring)."""

    counts: tuple[int, ...] | None = None
    halves: bool = False
    detect: float | None = None
    pilot: int | None = None
    max_seconds: float | None = None
    settings: dict = field(default_factory=dict)
    metrics: str | None = None
    model: Callable | None = None
    others: tuple = ()   # every adapter of the run: settled before each timed render


@dataclass
class Outcome:
    """A check on one renderer: the status, the judge's Result on the last render, the series' points."""

    renderer: str
    check: Check                 # as judged: the precision the renderer reports and the samples it rendered
    status: str = "ok"           # ok | not translatable | failed | skipped
    reason: str = ""
    error: BaseException | None = None   # what the adapter raised (status failed)
    result: Result | None = None
    rendered: Rendered | None = None     # the last render (the two halves merged)
    points: list = field(default_factory=list)
    budget: dict | None = None   # detect: the pilot, the chosen count, the cap and what the check reached
    stopped: str = ""            # the render the time cap stopped (OutOfTime), in words; the series ended before it
    model: str | None = None     # the model definition judged (Options.model); None: the case's closed form
    own: bool = True             # the expected image is the case's own closed form

    @property
    def device(self) -> dict:
        return (self.rendered.info or {}).get("device", {}) if self.rendered is not None else {}

    def raise_error(self) -> None:
        """Re-raise what the adapter raised (a caller that reports no failed status: the gate)."""
        if self.error is not None:
            raise self.error


@dataclass
class Queued:
    """A render of a check submitted to its adapter (both halves with Options.halves) in a run of seed `seed`;
    `fetch` collects it."""

    adapter: Adapter
    check: Check
    seed: int
    request: Request
    handles: tuple
    replicas: int | None = None

    def cancel(self) -> None:
        for h in self.handles:
            h.cancel()

    def fetch(self) -> tuple[Rendered, tuple | None, float]:
        """(the render, its halves' moments or None, the wall seconds of the collection: of the render itself
        when it runs here, of the wait for it when it was queued elsewhere)."""
        t = time.perf_counter()
        rs = [h.result() for h in self.handles]
        for r in rs:
            if not isinstance(r, Rendered):
                raise BadRender(f"the adapter returned {type(r).__name__}, not fredholm.adapters.Rendered")
        wall = time.perf_counter() - t
        if len(rs) == 1:
            return rs[0], None, wall
        return _merged(rs), tuple(r.moments for r in rs), wall


def _merged(rs: list[Rendered]) -> Rendered:
    """Renders of adjacent sample ranges at one seed as one: moments merged exactly, seconds, path vertices and
    tail histograms summed, the rest of the first's info."""
    a, b = rs
    info = dict(a.info)
    for k in ("vertices", "worker_seconds"):
        if k in a.info and k in b.info:
            info[k] = a.info[k] + b.info[k]
    tail = a.tail + b.tail if a.tail is not None and b.tail is not None else None
    return Rendered(a.moments.merge(b.moments), a.render_seconds + b.render_seconds,
                    a.build_seconds + b.build_seconds, info, tail)


def queue(ad: Adapter, check: Check, seed: int, opts: Options = Options(), series: int = 0,
          spp: int | None = None, prepare_first: bool = True, deadline: float | None = None) -> Queued:
    """Submit the render of `check` at count `spp` (default: the check's) with the seed of the `series`-th render
    of its label; `prepare_first`: the adapter's untimed preparation before it (once per check); `deadline`:
    the time.monotonic() at which the row's time cap ends (Request.deadline)."""
    from .gate.checks import check_seed

    n = None if is_fixed_output(ad) else (spp or check.spp)
    req = Request(check.case, dict(check.params), check.label, n, None, check_seed(seed, check.label, series),
                  check.precision, dict(opts.settings), deadline)
    return _submit(ad, check, seed, req, opts, prepare_first)


def _submit(ad: Adapter, check: Check | None, seed: int, req: Request, opts: Options, prepare_first: bool) -> Queued:
    if prepare_first:
        prepare(ad, req)
    settle([ad, *opts.others])   # no timed render while another renderer's threads still spin
    n = req.count
    n_rep = None if is_fixed_output(ad) else replicas.count_of(ad)
    if n_rep:
        return Queued(ad, check, seed, req, (Submitted(lambda: replicas.render(ad, req, n_rep)),), n_rep)
    if opts.halves and n is not None:
        h = n // 2
        parts = (replace(req, spp=None, samples=(0, h)), replace(req, spp=None, samples=(h, n)))
        return Queued(ad, check, seed, req, tuple(ad.submit(p) for p in parts))
    return Queued(ad, check, seed, req, (ad.submit(req),))


def render(ad: Adapter, req: Request, opts: Options = Options(), prepare_first: bool = True) -> Rendered:
    """One render of `req` as `run` renders (prepared, the others settled, replicated where the adapter asks),
    checked to be a Rendered of the case's resolution (else BadRender): for a caller that sets the seed itself
    (the pytest plugin's convergence check)."""
    r = _submit(ad, None, 0, req, opts, prepare_first).fetch()[0]
    sc = analytic_cases.get(req.case).scene(**req.params)
    _check_shape(r, (sc.height, sc.width), req.case, req.params)
    return r


def _check_shape(r: Rendered, shape, case: str, params: dict) -> None:
    if tuple(r.moments.mean.shape[:2]) != tuple(shape[:2]):
        raise BadRender(f"the adapter's image is {r.moments.mean.shape[1]}x{r.moments.mean.shape[0]}; "
                        f"case {case} with {params} is {shape[1]}x{shape[0]} (width x height)")


def _scene_shape(check: Check) -> tuple[int, int]:
    """The image the case renders, (height, width): its closed form's shape, without evaluating it."""
    sc = analytic_cases.get(check.case).scene(**check.params)
    return sc.height, sc.width


def _model(ad: Adapter, check: Check, r: Rendered, opts: Options):
    if opts.model is None:
        return None, analytic_cases.get(check.case).expected(**check.params), True
    name, e, own = opts.model(ad, check, r)
    return name, np.asarray(e, np.float64), own


def _judged(check: Check, r: Rendered, spp: int, level: float, seconds: float, halves, e, own: bool,
            per_pixel=None) -> Result:
    """The gate's judge on a render: its own variances where it gives them (else the between-pixel spread), its
    tail histogram, the degrees of freedom of replicated variances, the model's expected image."""
    from .gate.judging import judge

    m = r.moments
    npix = m.mean.shape[0] * m.mean.shape[1]
    info = r.info or {}
    busy = info.get("worker_seconds", r.render_seconds)   # on a cluster: the seconds the workers rendered
    sps = npix * spp / busy if busy and math.isfinite(busy) and busy > 0 else (
        info.get("samples_per_second") or 0.0)
    vps = info["vertices"] / (npix * spp) if "vertices" in info else info.get("vertices_per_sample", 0.0)
    return judge(check, m, level, seconds, info.get("build_options", ()), sps, vps,
                 per_pixel=None if r.has_variance else False, tail=r.tail, halves=halves, dof=r.dof,
                 expected=None if own else e)


def _failed(out: Outcome, exc: BaseException) -> Outcome:
    text = " ".join(str(exc).split())
    if not_translatable(exc):
        out.status, out.reason = "not translatable", text
    else:
        out.status, out.reason, out.error = "failed", f"{type(exc).__name__}: {text or type(exc).__name__}"[:300], exc
    return out


def _stopped(out: Outcome, exc: OutOfTime, n: int | None, cap: float | None) -> None:
    """The time cap stopped the render of `n` samples: the series ends at the last render finished (its budget,
    if any, says it was capped there)."""
    last = out.points[-1]["spp"]
    out.stopped = (f"the {cap:g} s cap stopped the render of {n} spp ({' '.join(str(exc).split())}); "
                   f"judged at {last} spp")
    if out.budget is not None:
        b = out.budget
        b["capped"] = True
        b["spp"] = last
        b["counts"] = [c for c in b["counts"] if c <= last]


def run(ad: Adapter, check: Check, seed: int, level: float, opts: Options = Options(), progress=None,
        first: Queued | None = None) -> Outcome:
    """`check` on `ad` (the module's docstring): the series, the judge on its last render at `level`.
    ``progress(outcome, j)`` is called after the j-th render; ``first`` is the first render already queued
    (`queue`). InputError (bad input) propagates; whatever else the adapter raises becomes the status. With
    ``max_seconds`` each request carries the cap's deadline; a render the adapter stops there (OutOfTime) ends
    the series, and the last render finished before it is judged (none: the check failed)."""
    out = Outcome(ad.name, check)
    ok, why = ad.available()
    if not ok:
        out.status, out.reason = "skipped", why
        return out
    fixed = is_fixed_output(ad)
    counts = (None,) if fixed else tuple(opts.counts or (check.spp,))
    if opts.detect is not None and not fixed:
        counts = (int(opts.pilot or counts[0]),)
    cap = opts.max_seconds
    deadline = time.monotonic() + cap if cap else None
    e = None
    halves = None
    j = 0
    while j < len(counts):
        n = counts[j]
        try:
            job = first if j == 0 and first is not None else queue(ad, check, seed, opts, j, n, j == 0, deadline)
            r, halves, wall = job.fetch()
            if e is None and (opts.model is not None or opts.metrics):
                out.model, e, out.own = _model(ad, check, r, opts)
            _check_shape(r, e.shape if e is not None else _scene_shape(check), check.case, check.params)
        except InputError:
            raise
        except OutOfTime as exc:
            if not out.points:
                return _failed(out, exc)
            _stopped(out, exc, n, cap)
            break
        except Exception as exc:
            return _failed(out, exc)
        m = r.moments
        spp = int(np.max(m.n + m.nan + m.inf)) if n is None else (
            replicas.total(n, job.replicas) if job.replicas else n)
        sec = r.render_seconds if math.isfinite(r.render_seconds) else None
        npix = m.mean.shape[0] * m.mean.shape[1]
        point = {"spp": spp, "seed": job.request.seed, "render_seconds": sec, "build_seconds": r.build_seconds,
                 "wall_seconds": wall, "samples_per_second": npix * spp / sec if sec else None,
                 "nan_count": m.nan_count, "inf_count": m.inf_count}
        if opts.metrics == "all":
            point["metrics"] = image_metrics.all_metrics(m.mean, e, sec)
        elif opts.metrics:
            point["metrics"] = {"rmse": image_metrics.rmse(m.mean, e),
                                "efficiency": image_metrics.efficiency(m.mean, e, sec) if sec else None}
        out.points.append(point)
        out.rendered = r
        prec = (r.info or {}).get("precision")
        out.check = replace(check, precision=prec if prec in ("f32", "f64") else (
            check.precision if check.precision in ("f32", "f64") else "f32"), spp=spp)
        if progress:
            progress(out, j)
        if opts.detect is not None and not fixed and j == 0:
            pilot = _judged(out.check, r, spp, level, sec or 0.0, halves, e, out.own)
            floor = detection_floor(level, ROUNDING[out.check.precision])
            out.budget = choose_budget(spp, pilot.min_detectable_bias, sec, opts.detect, floor, cap)
            if pilot.verdict == "non-finite":
                out.budget.update(spp=spp, counts=[spp], reason="the pilot is non-finite")
            counts = tuple(out.budget["counts"])
        elif out.budget is not None and cap is not None and sec and j + 1 < len(counts):
            counts = _recap(out, counts, j, cap)
        j += 1
    out.result = _judged(out.check, out.rendered, out.check.spp, level, out.points[-1]["wall_seconds"], halves, e,
                         out.own)
    return out
