"""Rendering: build the scene's program (once per feature set, cached), launch sample batches, merge moments.

Each launch covers every pixel for a fixed slice of sample indices; the slicing depends only on the sample
range and the image size, so a render is bitwise reproducible for a given device and precision. Sample ranges
are global indices: ``--samples 0:512`` and ``512:1024`` are disjoint, independent and merge into the same
moments as one 0:1024 render (to rounding).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from . import device as devmod, layout, program
from .errors import InputError
from .features import LOCKSTEP_GROUP, Features, detect
from .moments import Moments
from .pack import pack
from .program import BuildInfo
from .scene import Scene

TAIL_BINS, TAIL_OFFSET = 128, 63  # the sample-magnitude histogram of kernels/render.cl
SAMPLES_PER_LAUNCH = 1 << 18  # a launch per ~0.02-2 s: progress and Ctrl-C stay responsive
# A launch cuts each pixel's samples into blocks of BLOCK_SAMPLES, which at most MAX_ITEMS work-items take in turn
# (kernels/render.cl); a pixel's blocks are merged in a fixed order, so the moments depend on the launch plan
# only, never on the device, the work-group size or the number of work-items.
BLOCK_SAMPLES = 64
MAX_ITEMS = 4096


def launch_blocks(npix: int, count: int) -> tuple[int, int]:
    """(chunks, blocks) of a launch of ``count`` samples per pixel on ``npix`` pixels: ⌈count / BLOCK_SAMPLES⌉
    blocks per pixel."""
    chunks = -(-count // BLOCK_SAMPLES)
    return chunks, chunks * npix
_LAUNCHED: set = set()


def build_program(dev: devmod.Device, feats: Features, mutant: str | None = None):
    """Compile (or fetch from the in-process and on-disk caches, program.py) the program for this feature set."""
    return program.build(dev, feats.source(mutant), feats.build_options())


@dataclass
class RenderResult:
    moments: Moments
    features: Features
    build: BuildInfo
    render_seconds: float
    samples: tuple[int, int]
    seed: int
    precision: str
    vertices: int
    device: dict
    interrupted: bool = False
    stats: dict = field(default_factory=dict)
    # finite samples by binary magnitude: bin 0 zeros, bin 1 + (ilogb|x| + TAIL_OFFSET) (kernels/render.cl)
    tail: np.ndarray | None = None

    @property
    def spp(self) -> int:
        return self.samples[1] - self.samples[0]

    @property
    def samples_per_second(self) -> float:
        npix = self.moments.shape[0] * self.moments.shape[1]
        return npix * self.spp / self.render_seconds if self.render_seconds > 0 else float("inf")


def launch_plan(samples: tuple[int, int], npix: int,
                samples_per_launch: int = SAMPLES_PER_LAUNCH) -> list[tuple[int, int]]:
    """The canonical launches (start, count) of the sample range [a, b) on an image of npix pixels: slices of
    per = max(1, min(b − a, samples_per_launch // npix)) samples per pixel from a. The moments of a render are
    the launches' moments folded in this order from Moments.empty (floating-point merges are not associative),
    so a render split over processes or machines (fredholm/cluster.py) equals the single-process one bit for bit
    when it folds the same launches in the same order."""
    a, b = samples
    per = max(1, min(b - a, samples_per_launch // max(npix, 1)))
    return [(s, min(per, b - s)) for s in range(a, b, per)]


class Fold:
    """The moments of a sequence of launches, folded in the order they are added: total = total.merge(launch)
    from Moments.empty, the path vertices summed. ``add`` takes one launch's kernel output (the shifted sums
    K, S1, S2 and the counts n, NaN, Inf per pixel and channel, as Tracer.run gives them)."""

    def __init__(self, height: int, width: int, channels: int, start: int, progress=None, total: int = 0):
        self.shape = (height, width, channels)
        self.moments = Moments.empty(height, width, channels)
        self.vertices = 0
        self.done_to = start
        self._start, self._total, self._progress = start, total, progress

    def add(self, start: int, count: int, sums, vertices: int) -> None:
        self.moments = self.moments.merge(Moments.from_shifted_sums(self.shape, *sums))
        self.vertices += vertices
        self.done_to = start + count
        if self._progress is not None:
            self._progress(self.done_to - self._start, self._total)


class Tracer:
    """A scene made ready on a device for one seed and precision: the program built (cached per process, so a
    worker builds each feature set once), the scene packed and uploaded, the output buffers allocated.
    ``run(launches, on_launch)`` renders a list of launches (start, count) in order. Reusable: every launch
    overwrites the outputs, and each ``run`` starts the tail histogram from zero."""

    def __init__(self, scene: Scene, *, seed: int = 0, precision: str = "f32",
                 device: str | devmod.Device | None = None, local_size: int | None = None,
                 mutant: str | None = None):
        import pyopencl as cl

        if precision not in ("f32", "f64"):
            raise InputError("--precision", f"unknown precision {precision!r}", "use f32 or f64")
        if not (0 <= seed < 2 ** 32):
            raise InputError("--seed", f"{seed} is outside [0, 2^32)", "give an integer seed in [0, 4294967295]")
        dev = device if isinstance(device, devmod.Device) else devmod.select_device(device)
        if precision == "f64" and not dev.fp64:
            raise InputError("--precision", "f64 needs cl_khr_fp64, which this device lacks", "use f32")
        from .limits import check as check_limits; check_limits(scene, precision)  # noqa: E702  (limits.py)
        feats = detect(scene, precision, acc_fp64=dev.fp64)
        prg, binfo = build_program(dev, feats, mutant)
        pk = pack(scene, precision)
        packed = {**pk.counts, "n_materials": pk.reals["materials"].size // layout.MATERIAL_STRIDE}
        for kind in ("spheres", "disks", "rects", "points", "materials", "emitters"):
            if getattr(feats, "n_" + kind) != packed["n_" + kind]:   # the kernel's compile-time counts are the packed ones
                raise RuntimeError(f"{kind}: {getattr(feats, 'n_' + kind)} compiled, {packed['n_' + kind]} packed")
        W, H = scene.width, scene.height
        npix = W * H
        ctx, q = dev.context, dev.queue
        mf = cl.mem_flags
        real_t = np.float64 if precision == "f64" else np.float32
        acc_t = np.float64 if feats.acc_fp64 else np.float32

        def buf(arr):
            arr = np.ascontiguousarray(arr)
            return cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=arr)

        R, I, C = pk.reals, pk.ints, pk.counts
        inputs = [buf(R["spheres"]), np.int32(C["n_spheres"]), buf(R["disks"]), np.int32(C["n_disks"]),
                  buf(R["rects"]), np.int32(C["n_rects"]), buf(R["tris"]), buf(I["tri_info"]),
                  buf(R["nodes"]), buf(I["node_info"]), np.int32(C["n_nodes"]),
                  buf(R["emitters"]), buf(I["emitter_info"]), np.int32(C["n_emitters"]), np.int32(C["env_emitter"]),
                  buf(R["emit_tris"]), buf(R["emit_cdf"]), buf(R["points"]), np.int32(C["n_points"]),
                  buf(R["materials"]), buf(R["sensor"]), np.int32(W), np.int32(H)]
        nch = feats.channels
        self._acc_t, self._blocks, self._nch = acc_t, 0, nch   # output buffers: the largest launch's (_outputs)
        time_args = [buf(R["tdata"]), buf(I["tmap"])] if feats.time else []  # shutter and motion (motion.py)
        if local_size is None and feats.lockstep:
            local_size = LOCKSTEP_GROUP
        ls = local_size or 1
        self.out_v = np.empty(-(-MAX_ITEMS // ls) * ls, np.uint32)   # one count per work-item of the largest launch
        self.d_next = cl.Buffer(ctx, mf.READ_WRITE, 4)   # the launch's block counter
        # sample magnitudes by power of two, summed over the pixels and launches on the device (render.cl)
        self._tail = np.zeros(TAIL_BINS, np.uint32)
        self.d_tail = cl.Buffer(ctx, mf.READ_WRITE | mf.COPY_HOST_PTR, hostbuf=self._tail)
        self.d_v = cl.Buffer(ctx, mf.WRITE_ONLY, self.out_v.nbytes)
        self._ctx = ctx
        self._outputs(npix)
        it = scene.integrator
        max_depth = it.max_depth if it.max_depth >= 0 else 0x7FFFFFFF
        kern = cl.Kernel(prg, "render")
        lsize = (local_size,) if local_size else None
        extra = [buf(R["spectra"]), buf(R["cmf"]), buf(R["lambda_cdf"])] if feats.spectral else []
        zero = np.zeros(1, np.uint32)

        def launch(s, cnt):
            blocks = launch_blocks(npix, cnt)[1]
            self._outputs(blocks)
            items = max(1, min(blocks, MAX_ITEMS))
            gsize = (-(-items // local_size) * local_size,) if local_size else (items,)
            cl.enqueue_copy(q, self.d_next, zero)
            kern(q, gsize, lsize, *inputs, np.uint32(seed), np.uint32(s), np.uint32(cnt), np.uint32(BLOCK_SAMPLES),
                 self.d_next, np.int32(max_depth), np.int32(it.rr_start), real_t(pk.offset_rel), *self.d_acc,
                 *self.d_u, self.d_v, self.d_tail, *extra, *time_args)
            return gsize[0]

        # PoCL compiles the work-group function at the first launch of a kernel for a work-group size: do that with
        # an empty sample range and count it as build time, so that render_seconds is rendering only.
        key = (id(prg), lsize)
        if key not in _LAUNCHED:
            t0 = time.perf_counter()
            launch(0, 0)
            q.finish()
            binfo.seconds += time.perf_counter() - t0
            _LAUNCHED.add(key)
        self._launch, self.queue = launch, q
        self.scene, self.seed, self.precision, self.features, self.build = scene, seed, precision, feats, binfo
        self.device = dev.describe()
        self.shape = (H, W, nch)
        self.stats = {"bvh_depth": pk.bvh_depth, "triangles": pk.triangles}
        self._fresh = True   # the tail buffer is still the zeros it was created with

    def run(self, launches, on_launch) -> None:
        """Render the launches (start, count) in order; after each, ``on_launch(start, count, sums, vertices)``
        with sums = (K, S1, S2, n, NaN, Inf), host arrays that the next launch overwrites (copy to keep them),
        and the launch's path vertices. The tail histogram of these launches is then ``tail()``."""
        import pyopencl as cl

        q = self.queue
        if not self._fresh:
            cl.enqueue_copy(q, self.d_tail, np.zeros(TAIL_BINS, np.uint32))
        self._fresh = False
        H, W, nch = self.shape
        for s, cnt in launches:
            items = self._launch(s, cnt)
            chunks, blocks = launch_blocks(H * W, cnt)
            sums = [a[:blocks * nch] for a in self.outs_acc + self.outs_u]
            for h, d in zip(sums + [self.out_v], self.d_acc + self.d_u + [self.d_v]):
                cl.enqueue_copy(q, h, d)
            q.finish()
            vertices = int(self.out_v[:items].sum(dtype=np.uint64))
            if chunks > 1:   # a pixel's blocks merged in a fixed binary tree, handed on as sums about their mean
                m = Moments.from_shifted_sums((chunks, H, W, nch), *sums).tree_merge()
                sums = (m.mean, np.zeros_like(m.mean), m.m2, m.n, m.nan, m.inf)
            on_launch(s, cnt, sums, vertices)

    def _outputs(self, blocks: int) -> None:
        """Output buffers for at least ``blocks`` blocks (kept, and grown when a launch needs more)."""
        import pyopencl as cl

        if blocks <= self._blocks:
            return
        nch, mf = self._nch, cl.mem_flags
        self.outs_acc = [np.empty(nch * blocks, self._acc_t) for _ in range(3)]
        self.outs_u = [np.empty(nch * blocks, np.uint32) for _ in range(3)]
        self.d_acc = [cl.Buffer(self._ctx, mf.WRITE_ONLY, o.nbytes) for o in self.outs_acc]
        self.d_u = [cl.Buffer(self._ctx, mf.WRITE_ONLY, o.nbytes) for o in self.outs_u]
        self._blocks = blocks

    def tail(self) -> np.ndarray:
        """The sample-magnitude histogram of the last ``run`` (uint64)."""
        import pyopencl as cl

        cl.enqueue_copy(self.queue, self._tail, self.d_tail)
        self.queue.finish()
        return self._tail.astype(np.uint64)


def render(scene: Scene, spp: int | None = None, *, samples: tuple[int, int] | None = None, seed: int = 0,
           precision: str = "f32", device: str | devmod.Device | None = None, progress=None,
           local_size: int | None = None, samples_per_launch: int = SAMPLES_PER_LAUNCH,
           mutant: str | None = None) -> RenderResult:
    """Render ``scene`` for the sample indices ``samples`` = (begin, end) (or 0:spp). ``progress`` is an
    optional callable(done, total) called after each launch; ``mutant`` plants a catalogued bug (tests only)."""
    a, b = check_samples(spp, samples)
    tr = Tracer(scene, seed=seed, precision=precision, device=device, local_size=local_size, mutant=mutant)
    plan = launch_plan((a, b), scene.width * scene.height, samples_per_launch)
    fold = Fold(*tr.shape, a, progress, b - a)
    t0 = time.perf_counter()
    interrupted = False
    try:
        tr.run(plan, fold.add)
    except KeyboardInterrupt:
        interrupted = True
    seconds = time.perf_counter() - t0
    return RenderResult(fold.moments, tr.features, tr.build, seconds, (a, fold.done_to), seed, precision,
                        fold.vertices, tr.device, interrupted, {**tr.stats, "samples_per_launch": plan[0][1]},
                        tr.tail())


def check_samples(spp: int | None, samples: tuple[int, int] | None) -> tuple[int, int]:
    """The sample range of a render call: ``samples`` = (a, b), or 0:spp."""
    if samples is None:
        if spp is None:
            raise InputError("--spp", "missing", "give --spp N or --samples A:B")
        samples = (0, spp)
    a, b = samples
    if not (0 <= a < b <= 0xFFFFFFFF):
        raise InputError("--samples", f"{a}:{b} is not a non-empty range in [0, 2^32)", "give A:B with 0 <= A < B")
    return a, b
