"""Renders on a Dask cluster (`--cluster ADDRESS|local:N`, or FREDHOLM_CLUSTER), bit for bit the single-process
render (docs/cluster.md).

A render's sample range is cut into the tracer's canonical launches (reference_renderer.render.launch_plan:
slices of a fixed number of samples per pixel, set by the range and the image size alone). Consecutive launches
are grouped into tasks; a worker renders its task's launches with the same Tracer the local render uses and
returns each launch's kernel sums (K, S1, S2 and the counts), not their merge. The host folds the launches in
the canonical order from Moments.empty, exactly as the local loop does (reference_renderer.render.Fold):
floating-point merges are not associative, so only the same merges in the same order give the same bits, and
they do whatever the number of workers or the grouping. The tail histogram and the path vertices are integer
sums. A launch's counts, when every sample of it was finite (n = count, no NaN or Inf), travel as None.

Faults: a worker that dies mid-task loses its task, which the scheduler runs again elsewhere (the task is a pure
function of the scene, the launches, the seed and the precision: the same bits); a task that raises is reported
with its row and sample range (an InputError or PlatformError from the worker keeps its exit code); Ctrl-C
cancels the run's tasks. A worker builds each kernel once (reference_renderer.render's per-process program
cache) and keeps the last few Tracers, so the tasks of one render pack and upload the scene once per worker.
"""

from __future__ import annotations

import hashlib
import logging
import math
import os
import pickle
import signal
import sys
import threading
import time
import uuid
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

import fredholm
from reference_renderer.errors import FredholmError, InputError, PlatformError
from reference_renderer.limits import check as check_limits
from reference_renderer.render import SAMPLES_PER_LAUNCH, Fold, RenderResult, Tracer, check_samples, launch_plan
from reference_renderer.scene import Scene

ENV = "FREDHOLM_CLUSTER"
FIX = "install it with `pip install 'fredholm[cluster]'` (on every worker too)"
# launches per task: at most this many, and at most TASK_BYTES of launch sums on the way back
TASK_LAUNCHES = 16
TASK_BYTES = 64 << 20
TASKS_PER_THREAD = 4   # tasks a render is cut into per worker thread, when it has enough launches
RETRIES = 1            # re-runs of a task that raised (a worker that died is handled by the scheduler itself)


class TaskError(FredholmError):
    """A render task failed on the cluster; the message names the row and the sample range."""


def spec_of(value: str | None) -> str | None:
    """The cluster asked for: --cluster, else $FREDHOLM_CLUSTER; None (or empty) renders in this process."""
    v = value if value is not None else os.environ.get(ENV)
    return (v.strip() or None) if v else None


def session_of(args, progress: bool = False) -> "Session | None":
    """The Dask cluster of a command's --cluster or $FREDHOLM_CLUSTER, connected, or None (render here)."""
    spec = spec_of(getattr(args, "cluster", None))
    return Session(spec, progress=progress) if spec else None


def _distributed():
    try:
        import distributed
    except ImportError:
        raise InputError("--cluster", "dask.distributed is not installed", FIX) from None
    return distributed


def worker_versions() -> dict:
    """Run on each worker: what must match the host for the same bits."""
    import pyopencl

    return {"fredholm": fredholm.__version__, "pyopencl": pyopencl.VERSION_TEXT,
            "host": os.uname().nodename, "cpus": os.cpu_count() or 1}


# ---------------------------------------------------------------------------------------------------------------
# the worker side


def dask_setup(worker) -> None:
    """A LocalCluster's worker preload (this module): its processes share the terminal's process group, so a
    Ctrl-C reaches them too; they leave it to the host, which cancels the tasks and closes them."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)

_LOCK = threading.Lock()           # one task at a time on a worker's device (its threads share one queue)
_TRACERS: OrderedDict = OrderedDict()
_KEEP_TRACERS = 4


def _tracer(key, scene, seed, precision, device, mutant, local_size) -> Tracer:
    tr = _TRACERS.pop(key, None)
    if tr is None:
        tr = Tracer(scene, seed=seed, precision=precision, device=device, mutant=mutant, local_size=local_size)
    _TRACERS[key] = tr
    while len(_TRACERS) > _KEEP_TRACERS:
        _TRACERS.popitem(last=False)
    return tr


def render_task(scene: Scene, scene_key: str, launches: list, seed: int, precision: str, device, mutant,
                local_size=None) -> dict:
    """One task on a worker: the launches (start, count) of one render, each launch's sums kept apart."""
    out = []

    def keep(s, cnt, sums, vertices):
        K, S1, S2, n, nan, inf = sums
        finite = not nan.any() and not inf.any() and bool((n == cnt).all())
        counts = (None, None, None) if finite else (n.copy(), nan.copy(), inf.copy())
        out.append((s, cnt, (K.copy(), S1.copy(), S2.copy()) + counts, vertices))

    with _LOCK:
        tr = _tracer((scene_key, seed, precision, device, mutant, local_size), scene, seed, precision, device,
                     mutant, local_size)
        t0 = time.perf_counter()
        tr.run(launches, keep)
        seconds = time.perf_counter() - t0
        tail = tr.tail()
    return {"launches": out, "tail": tail, "seconds": seconds, "build": tr.build, "features": tr.features,
            "device": tr.device, "stats": tr.stats, "host": os.uname().nodename}


def _sums(packed, cnt):
    K, S1, S2, n, nan, inf = packed
    if n is None:
        n = np.full(K.shape, cnt, np.uint32)
        nan = inf = np.zeros(K.shape, np.uint32)
    return (K, S1, S2, n, nan, inf)


# ---------------------------------------------------------------------------------------------------------------
# the host side


@dataclass
class Capacity:
    address: str
    workers: int
    threads: int
    cores: int       # the CPUs of the workers' distinct hosts
    hosts: int

    def as_dict(self) -> dict:
        return {"address": self.address, "workers": self.workers, "threads": self.threads, "cores": self.cores,
                "hosts": self.hosts}



def describe(c: dict) -> str:
    """A run's cluster (Capacity.as_dict() with its wall_seconds) in words, for the reports."""
    return (f"{c['workers']} worker{'s' * (c['workers'] != 1)} ({c['threads']} threads) on {c['hosts']} "
            f"host{'s' * (c['hosts'] != 1)} with {c['cores']} cores (scheduler {c['address']}); "
            f"wall time {c['wall_seconds']:.1f} s")


@dataclass
class Pending:
    """A render submitted to the cluster: its tasks in launch order; ``result()`` folds them."""

    session: "Session"
    label: str
    scene: Scene
    samples: tuple[int, int]
    seed: int
    precision: str
    tasks: list            # [(launches, future)] in the canonical order
    progress: object = None
    t0: float = field(default_factory=time.perf_counter)

    def cancel(self) -> None:
        self.session.client.cancel([f for _, f in self.tasks])

    def result(self) -> RenderResult:
        """Fold the tasks' launches in the canonical order as they arrive. On Ctrl-C the run's tasks are
        cancelled and the result is marked interrupted (the samples folded so far), as a local render's."""
        distributed = _distributed()
        a, b = self.samples
        index = {f.key: i for i, (_, f) in enumerate(self.tasks)}
        got: dict[int, dict] = {}
        fold = None
        nxt = 0
        tail = np.zeros(0, np.uint64)
        first = None
        devices = set()
        worker_seconds = 0.0
        interrupted = False
        try:
            for fut in distributed.as_completed([f for _, f in self.tasks]):
                i = index[fut.key]
                got[i] = self._get(fut, self.tasks[i][0])
                self.session._tick(self.tasks[i][0], self.scene)
                while nxt in got:
                    r = got.pop(nxt)
                    if fold is None:
                        first = r
                        fold = Fold(self.scene.height, self.scene.width, r["features"].channels, a,
                                    self.progress, b - a)
                        tail = np.zeros_like(r["tail"])
                    for s, cnt, packed, vertices in r["launches"]:
                        fold.add(s, cnt, _sums(packed, cnt), vertices)
                    tail = tail + r["tail"]
                    worker_seconds += r["seconds"]
                    devices.add((r["host"], r["device"]["device"], r["device"]["driver_version"],
                                 r["build"].source_sha1))
                    nxt += 1
        except KeyboardInterrupt:
            self.cancel()
            interrupted = True
        except BaseException:
            self.cancel()
            raise
        seconds = time.perf_counter() - self.t0
        if fold is None:   # interrupted before the first task came back
            raise KeyboardInterrupt
        kernels = {d[1:] for d in devices}
        stats = {**first["stats"], "samples_per_launch": first["launches"][0][1],
                 "cluster": {**self.session.capacity.as_dict(), "tasks": len(self.tasks),
                             "worker_seconds": worker_seconds, "wall_seconds": seconds,
                             "mixed_devices": len(kernels) > 1}}
        if len(kernels) > 1:
            print(f"fredholm: warning: {self.label}: the workers used {len(kernels)} different devices or kernel "
                  "sources; the render is not bitwise reproducible on one machine", file=sys.stderr)
        return RenderResult(fold.moments, first["features"], first["build"], seconds, (a, fold.done_to), self.seed,
                            self.precision, fold.vertices, first["device"], interrupted, stats, tail)

    def _get(self, fut, launches) -> dict:
        try:
            return fut.result()
        except (InputError, PlatformError):
            raise
        except KeyboardInterrupt:
            raise
        except Exception as exc:
            s0, s1 = launches[0][0], launches[-1][0] + launches[-1][1]
            text = " ".join(str(exc).split()) or type(exc).__name__
            raise TaskError(f"{self.label}: the task for samples {s0}:{s1} failed on the cluster: "
                            f"{type(exc).__name__}: {text}"[:400]) from exc


class Session:
    """A connection to a Dask cluster (a LocalCluster it started, or a scheduler's address) that renders.
    ``render(scene, ...)`` has the signature of reference_renderer.render.render; ``submit`` starts one and
    returns a Pending, so that a caller can queue many renders (the gate's checks) before folding any."""

    def __init__(self, spec: str, progress: bool = False):
        distributed = _distributed()
        self.spec, self._cluster = spec, None
        self._bar = None
        if spec.startswith("local:") or spec == "local":
            n = spec.partition(":")[2] or str(os.cpu_count() or 1)
            if not n.isdigit() or int(n) < 1:
                raise InputError("--cluster", f"{spec!r}: {n!r} is not a number of workers", "write local:2")
            # the workers share this machine's cores: each one's PoCL gets its share of them (PoCL would start a
            # thread per core in every worker). The thread count does not change a bit: a work-item is a pixel.
            share = str(max(1, (os.cpu_count() or 1) // int(n)))
            env = {"POCL_MAX_PTHREAD_COUNT": os.environ.get("POCL_MAX_PTHREAD_COUNT", share)}
            # CRITICAL: a worker's heartbeat cut off as the cluster closes is logged as an error; a task's own
            # failure comes back through its future
            self._cluster = distributed.LocalCluster(n_workers=int(n), threads_per_worker=1, processes=True,
                                                     dashboard_address=":0", silence_logs=logging.CRITICAL,
                                                     env=env, preload=[__name__])
            self.client = distributed.Client(self._cluster)
        else:
            try:
                self.client = distributed.Client(spec, timeout="10s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise InputError("--cluster", f"no Dask scheduler answers at {spec!r} ({type(exc).__name__})",
                                 "give the scheduler's address (tcp://HOST:8786) or local:N") from None
        try:
            self._check_workers()
        except BaseException:
            self.close()
            raise
        if progress:
            from tqdm import tqdm

            self._bar = tqdm(total=0, unit="Msample", desc="cluster", leave=False, file=sys.stderr)

    def _check_workers(self) -> None:
        if not self.client.scheduler_info().get("workers"):
            self.client.wait_for_workers(1, timeout=30)
        try:
            vs = self.client.run(worker_versions)
        except Exception as exc:
            raise InputError("--cluster", f"the workers cannot run fredholm ({type(exc).__name__}: {exc})",
                             f"install fredholm {fredholm.__version__} and its dependencies on every worker") from None
        bad = {w: v["fredholm"] for w, v in vs.items() if v["fredholm"] != fredholm.__version__}
        if bad:
            w, v = next(iter(bad.items()))
            raise InputError("--cluster", f"worker {w} has fredholm {v}, this host {fredholm.__version__}",
                             f"install fredholm {fredholm.__version__} on every worker")
        info = self.client.scheduler_info()["workers"]
        cpus = {}
        for w, v in vs.items():
            cpus[v["host"]] = v["cpus"]
        self.capacity = Capacity(self.client.scheduler.address, len(info),
                                 sum(int(x.get("nthreads", 1)) for x in info.values()), sum(cpus.values()), len(cpus))

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()

    def __enter__(self) -> "Session":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _tick(self, launches, scene) -> None:
        if self._bar is not None:
            self._bar.update(sum(c for _, c in launches) * scene.width * scene.height / 1e6)

    def submit(self, scene: Scene, spp: int | None = None, *, samples: tuple[int, int] | None = None,
               seed: int = 0, precision: str = "f32", device=None, progress=None, mutant: str | None = None,
               label: str | None = None, local_size: int | None = None,
               samples_per_launch: int = SAMPLES_PER_LAUNCH) -> Pending:
        """Queue a render (the arguments of reference_renderer.render.render, and ``label``, the row named when
        a task fails). Nothing is rendered on this host."""
        a, b = check_samples(spp, samples)
        if precision not in ("f32", "f64"):
            raise InputError("--precision", f"unknown precision {precision!r}", "use f32 or f64")
        if not (0 <= seed < 2 ** 32):
            raise InputError("--seed", f"{seed} is outside [0, 2^32)", "give an integer seed in [0, 4294967295]")
        check_limits(scene, precision)   # bad input fails here, before anything is queued
        npix = scene.width * scene.height
        plan = launch_plan((a, b), npix, samples_per_launch)
        # sums per launch on the way back: three accumulators per pixel and channel (at most 8 bytes, 4 channels
        # being a bound for the films here), so a task's reply stays within TASK_BYTES
        per_launch = npix * 4 * 3 * 8
        k = max(1, min(TASK_LAUNCHES, TASK_BYTES // per_launch,
                       math.ceil(len(plan) / (TASKS_PER_THREAD * max(self.capacity.threads, 1)))))
        blob = pickle.dumps(scene, protocol=pickle.HIGHEST_PROTOCOL)
        key = hashlib.sha1(blob).hexdigest()
        label = label or scene.name
        tag = uuid.uuid4().hex[:8]
        tasks = []
        for j in range(0, len(plan), k):
            ls = plan[j:j + k]
            fut = self.client.submit(render_task, scene, key, ls, seed, precision, device, mutant, local_size,
                                     key=f"fredholm-{label}-{seed}-{ls[0][0]}-{tag}", retries=RETRIES,
                                     priority=-self._order(), pure=False)
            tasks.append((ls, fut))
        if self._bar is not None:
            self._bar.total += (b - a) * npix / 1e6
            self._bar.refresh()
        return Pending(self, label, scene, (a, b), seed, precision, tasks, progress)

    _n = 0

    def _order(self) -> int:
        Session._n += 1
        return Session._n

    def render(self, scene: Scene, spp: int | None = None, **kw) -> RenderResult:
        """reference_renderer.render.render on the cluster: the same arguments, the same bits."""
        return self.submit(scene, spp, **kw).result()
