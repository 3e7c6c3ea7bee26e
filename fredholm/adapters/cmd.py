r"""`cmd:NAME` — any renderer with a command line, described once (fredholm/adapters/cmd_renderers.py).

A render of a request (docs/cmd.md):

1. the case's scene is written in the renderer's format (fredholm/adapters/cmd_formats.py: fredholm JSON + OBJ,
   pbrt-v4, Mitsuba 3 XML); a scene the format cannot express is `NotTranslatable` with the reason, which
   compare and `fredholm coverage` print;
2. for each seed (one, or the R replicas where the image has no variance channels: fredholm/replicas.py) the
   command runs in a scratch directory of its own holding the scene files, as its working directory, in a
   process group of its own, with the description's environment added; its placeholders are filled (the
   sample count, the seed in [0, 2^31), the paths);
3. the image is read (`read_image`: the description's mean, variance and count channels) into `Moments`, and
   the scratch directory is removed — on a failure too, so that nothing is left behind but the report.

A run is killed with its whole process group (os.killpg, SIGKILL) at the description's `timeout`, or earlier at
the caller's time cap (`Request.deadline`, from `--max-seconds`): the first is the row `failed`, the second is
`OutOfTime`, and the runner judges the renders the row finished before it (fredholm/runner.py). A command that
exits non-zero or by a signal, times out, writes no image, an unreadable one, one without the channels named or
one of another size than the scene is `failed` (`CommandFailed`) with the exit code and the last lines of its
stderr (or stdout).

A render with a sample range [a, b) (a batch) runs b − a samples at a seed mixed with a, so that batches of
one seed are independent. The render seconds are the command's wall time (its start-up included: the time a
user waits for the image); the build seconds the scene's export. On a cluster (`cluster`, a
fredholm.cluster.Session, from `--cluster`) the runs of a render — its replicas — are tasks on the workers:
a task carries the scene files and runs the command in a scratch directory on its worker (`run_job`).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from reference_renderer.errors import InputError
from reference_renderer.moments import Moments

from .base import Adapter, OutOfTime, Rendered, Request
from .cmd_formats import FORMATS, SEED_LIMIT
from .cmd_renderers import Description, Image, find

STDERR_LINES = 3        # the last lines of stderr a failure quotes
LINE_CHARS = 120        # each at most this long


class CommandFailed(Exception):
    """The command failed (the message: the renderer, the exit code or the reason, the last lines of stderr)."""


@dataclass(frozen=True)
class Job:
    """One run of a renderer's command: everything a worker needs, the scene files included (name → bytes)."""

    name: str
    command: tuple[str, ...]
    values: dict              # spp, seed, threads, here (the rest is filled where it runs)
    env: tuple[tuple[str, str], ...]
    files: tuple[tuple[str, bytes], ...]
    scene: str                # the scene file's name among `files`
    image: Image
    limit: float              # seconds before the process group is killed
    capped: bool              # the limit is the caller's time cap (else the description's timeout)


@dataclass
class JobResult:
    seconds: float
    exit_code: int | None = None
    killed: bool = False
    tail: str = ""
    channels: dict | None = None     # name -> float64 array, where the image was read
    header: dict | None = None
    problem: str = ""                # why the image could not be read


def _tail(path: Path) -> str:
    try:
        lines = [ln.strip() for ln in path.read_text(errors="replace").splitlines() if ln.strip()]
    except OSError:
        return ""
    return " | ".join(ln[:LINE_CHARS] for ln in lines[-STDERR_LINES:])


def _kill(p: subprocess.Popen) -> None:
    try:
        os.killpg(p.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    p.wait()


def run_job(job: Job) -> JobResult:
    """Run `job` in a fresh scratch directory (removed on return), killing its process group at `job.limit`
    seconds; read the image's channels. Here or on a cluster's worker."""
    with tempfile.TemporaryDirectory(prefix=f"fredholm-cmd-{job.name}-") as tmp:
        work = Path(tmp) / "work"
        work.mkdir()
        for name, data in job.files:
            f = work / name
            f.parent.mkdir(parents=True, exist_ok=True)
            f.write_bytes(data)
        out = work / job.image.file
        values = dict(job.values, scene=str(work / job.scene), out=str(out), workdir=str(work), python=sys.executable)
        argv = [a.format(**values) for a in job.command]
        env = {**os.environ, **dict(job.env)}
        errf, outf = Path(tmp) / "stderr", Path(tmp) / "stdout"
        t0 = time.perf_counter()
        with open(errf, "wb") as e, open(outf, "wb") as o:
            try:
                p = subprocess.Popen(argv, cwd=work, env=env, stdin=subprocess.DEVNULL, stdout=o, stderr=e,
                                     start_new_session=True)   # its own process group: killed whole
            except OSError as exc:
                return JobResult(0.0, None, False, f"{argv[0]}: {exc.strerror or exc}")
            try:
                p.wait(timeout=max(job.limit, 0.0))
            except subprocess.TimeoutExpired:
                _kill(p)
                return JobResult(time.perf_counter() - t0, None, True, _tail(errf) or _tail(outf))
            except BaseException:   # Ctrl-C: no renderer left running
                _kill(p)
                raise
            finally:
                try:   # what the command left running in its group (a daemon child) goes with it
                    os.killpg(p.pid, signal.SIGKILL)
                except (ProcessLookupError, PermissionError):
                    pass
        seconds = time.perf_counter() - t0
        res = JobResult(seconds, p.returncode, False, _tail(errf) or _tail(outf))
        if p.returncode == 0:
            if not out.is_file():
                res.problem = f"no image {job.image.file}"
            else:
                try:
                    res.channels, res.header = read_channels(out, job.image)
                except ValueError as exc:
                    res.problem = str(exc)
        return res


def read_channels(path: Path, image: Image) -> tuple[dict, dict]:
    """The image's named channels (float64) and its header attributes spp and render_seconds (ValueError: why
    not)."""
    import OpenEXR

    try:
        f = OpenEXR.File(str(path), separate_channels=True)
        ch, h = f.channels(), f.header()
    except Exception as exc:
        raise ValueError(f"{image.file} is not a readable EXR ({type(exc).__name__}: {exc})") from None
    names = list(image.mean) + list(image.variance or ()) + list(image.count or ())
    missing = [c for c in names if c not in ch]
    if missing:
        raise ValueError(f"{image.file} has no channel {missing[0]} (it has {', '.join(sorted(ch)) or 'none'})")
    header = {}
    for key, keys in (("spp", ("spp", "samplesPerPixel")), ("render_seconds", ("render_seconds", "renderTimeSeconds"))):
        for k in keys:
            v = h.get(k)
            if v is not None:
                header[key] = v.decode() if isinstance(v, bytes) else v
                break
    return {c: np.asarray(ch[c].pixels, np.float64) for c in names}, header


def _seed(seed: int, a: int) -> int:
    """The seed written for a render of sample range [a, …): the request's, mixed with a for a batch."""
    return (seed + a * 2654435761) % SEED_LIMIT if a else seed % SEED_LIMIT


class CmdAdapter(Adapter):
    """A renderer described by a `Description`: the module's docstring."""

    runs_on_cluster = True

    def __init__(self, desc: Description):
        self.desc = desc
        self.name = f"cmd:{desc.name}"
        self.format = FORMATS[desc.format]
        self.replicas = None if desc.has_variance else desc.replicas
        self.cluster = None

    def _program(self) -> str:
        return self.desc.command[0].format(python=sys.executable, here=self.desc.here, threads=self.desc.threads,
                                           spp=1, seed=0, scene="", out="", workdir="")

    def available(self) -> tuple[bool, str]:
        prog = self._program()
        if os.sep in prog:
            ok = os.path.isfile(prog) and os.access(prog, os.X_OK)
        else:
            ok = shutil.which(prog) is not None
        return (True, "") if ok else (False, f"{self.name}: the program {prog!r} is not found or not executable "
                                      f"(install it, or fix command in {self.desc.source})")

    def _scene(self, case: str, params: dict):
        import analytic_cases

        return analytic_cases.get(case).scene(**params)

    def translate(self, case: str, params: dict) -> str:
        """The scene file's name in the renderer's format (raises NotTranslatable), written to a scratch
        directory that is removed."""
        with tempfile.TemporaryDirectory(prefix="fredholm-cmd-") as tmp:
            return self.format.write(self._scene(case, params), Path(tmp), self.desc.image.file, 1, 0,
                                     self.desc.variant)

    def model_definition(self, case: str, params: dict) -> str | None:
        return self.format.model_definition(case, params, self.desc.variant)

    def expected(self, case: str, params: dict) -> np.ndarray | None:
        return self.format.expected(case, params, self.desc.variant)

    def _files(self, scene, spp: int, seed: int) -> tuple[str, tuple]:
        with tempfile.TemporaryDirectory(prefix="fredholm-cmd-") as tmp:
            d = Path(tmp)
            main = self.format.write(scene, d, self.desc.image.file, spp, seed, self.desc.variant)
            files = tuple((str(f.relative_to(d)), f.read_bytes()) for f in sorted(d.rglob("*")) if f.is_file())
        return main, files

    def _job(self, req: Request, scene, spp: int, seed: int) -> Job:
        main, files = self._files(scene, spp, seed)
        limit, capped = self.desc.timeout, False
        if req.deadline is not None:
            left = req.deadline - time.monotonic()
            if left < limit:
                limit, capped = left, True
        return Job(self.desc.name, self.desc.command, {"spp": spp, "seed": seed, "threads": self.desc.threads,
                                                       "here": self.desc.here},
                   self.desc.env, files, main, self.desc.image, limit, capped)

    def render_request(self, req: Request) -> Rendered:
        return self.render_replicas(req, req.count, [req.seed])[0]

    def render_replicas(self, req: Request, spp: int, seeds: list[int]) -> list[Rendered]:
        """One run per seed (on the cluster's workers at once, where there is one), each read and checked."""
        if req.settings:
            key = next(iter(req.settings))
            raise InputError(f"--plan row {req.label}: renderer.{self.name}.{key}", "not a setting of a cmd: renderer",
                             "use counts, max_seconds or pilot; the renderer's own options go in its command")
        if not spp:
            raise InputError("--spp", f"{self.name} needs a sample count", "give the request spp or samples")
        a = req.samples[0] if req.samples is not None else 0
        scene = self._scene(req.case, dict(req.params))
        t0 = time.perf_counter()
        jobs = [self._job(req, scene, spp, _seed(s, a)) for s in seeds]
        build = (time.perf_counter() - t0) / len(jobs)
        if self.cluster is not None:
            futs = [self.cluster.client.submit(run_job, j, pure=False) for j in jobs]
            results = [f.result() for f in futs]
        else:
            results = [run_job(j) for j in jobs]
        return [self._rendered(j, r, scene, spp, build) for j, r in zip(jobs, results)]

    def _rendered(self, job: Job, r: JobResult, scene, spp: int, build: float) -> Rendered:
        tail = f"; stderr: {r.tail}" if r.tail else ""
        if r.killed and job.capped:
            raise OutOfTime(f"{self.name}: killed at the time cap after {r.seconds:.1f} s (seed {job.values['seed']})")
        if r.killed:
            raise CommandFailed(f"{self.name}: killed after its timeout of {self.desc.timeout:g} s{tail}")
        if r.exit_code is None:
            raise CommandFailed(f"{self.name}: cannot start: {r.tail}")
        if r.exit_code != 0:
            how = (f"killed by signal {signal.Signals(-r.exit_code).name}" if r.exit_code < 0 and
                   -r.exit_code in signal.valid_signals() else f"exit code {r.exit_code}")
            raise CommandFailed(f"{self.name}: {how}{tail}")
        if r.channels is None:
            raise CommandFailed(f"{self.name}: exit code 0 but {r.problem}{tail}")
        m, n_header = self._moments(job.image, r, spp)
        if m.mean.shape[:2] != (scene.height, scene.width):
            raise CommandFailed(f"{self.name}: exit code 0 but the image is {m.mean.shape[1]}x{m.mean.shape[0]}, "
                                f"the scene {scene.width}x{scene.height} (width x height){tail}")
        m = self.format.judged(m, scene)
        info = {"renderer": "cmd", "name": self.desc.name, "command": list(job.command), "format": self.desc.format,
                "seed": job.values["seed"], "spp": spp, "spp_in_image": n_header, "exit_code": 0,
                "precision": "unknown", "image": job.image.file,
                "variance": "the image's" if job.image.variance else "none (replicas)"}
        if r.header and "render_seconds" in r.header:
            info["renderer_seconds"] = r.header["render_seconds"]
        return Rendered(m, r.seconds, build, info)

    def _moments(self, image: Image, r: JobResult, spp: int) -> tuple[Moments, int | None]:
        ch = r.channels
        stack = lambda names: np.stack([ch[c] for c in (list(names) * 3)[:3]], -1)  # noqa: E731 (1 → 3)
        mean = stack(image.mean)
        n_header = None
        if r.header and "spp" in r.header:
            try:
                n_header = int(r.header["spp"])
            except (TypeError, ValueError):
                raise CommandFailed(f"{self.name}: the image's spp attribute {r.header['spp']!r} is not an integer")
        if image.count:
            n = stack(image.count)
            if not (np.isfinite(n).all() and (n >= 1).all() and (n == np.round(n)).all()):
                raise CommandFailed(f"{self.name}: the count channels {', '.join(image.count)} are not integers >= 1")
            n = n.astype(np.uint64)
        else:
            n = np.full(mean.shape, n_header or spp, np.uint64)
        var = stack(image.variance) if image.variance else None
        return Moments.from_pixel_means(mean, n, var), n_header


def from_spec(arg: str | None) -> CmdAdapter:
    """`cmd:NAME` (a renderer described by --renderers or a plan) or `cmd:FILE.toml[#NAME]`."""
    return CmdAdapter(find(arg))

