"""The probe: a BSDF's OpenCL eval/pdf/sample run on numpy arrays, from the very `.cl` code the tracer uses.

    p = Probe("conductor", precision="f32")
    rec = p.record(albedo=1, alpha=0.2, eta=0.2, k=3)      # checked and packed like a scene material
    f = p.eval(rec, wi, wo); q = p.pdf(rec, wi, wo); wi, w, pdf, flags = p.sample(rec, wo, u)

A user's own BSDF: ``Probe.from_source("mine", text, params=("roughness",))`` compiles ``text`` (which defines
``mine_eval``, ``mine_pdf``, ``mine_sample`` with the signatures of brdfs/lambert.cl) with the same headers.
``transforms`` (file name → function(text) → text) plant a bug in a source for the mutant catalogue.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from reference_renderer import bsdfs, device as devmod, layout, program
from reference_renderer.errors import InputError

from . import HERE

KERNELS = program.KERNELS


@dataclass
class _Mat:
    type: str
    albedo: tuple
    params: dict = field(default_factory=dict)


class Probe:
    def __init__(self, name: str, precision: str = "f32", device=None,
                 transforms: dict[str, Callable[[str], str]] | None = None, *, source: str | None = None,
                 params: tuple[str, ...] = (), check=None, pack=None, microfacet: bool | None = None):
        if precision not in ("f32", "f64"):
            raise InputError("precision", f"unknown precision {precision!r}", "use f32 or f64")
        self.name, self.precision = name, precision
        self.dev = device if isinstance(device, devmod.Device) else devmod.select_device(device)
        if precision == "f64" and not self.dev.fp64:
            raise InputError("precision", "f64 needs cl_khr_fp64, which this device lacks", "use f32")
        self.real = np.float64 if precision == "f64" else np.float32
        transforms = dict(transforms or {})
        defines = []
        if source is None:
            m = bsdfs.get(name, "brdf")
            self.model, self.type_id, self.params = m, m.type_id, m.params
            self._check, self._pack = m.check, m.pack
            files = [program.piece(f) for f in m.files()]
            files += [("bsdf_models (generated)", bsdfs.dispatch_prelude([name])),
                      program.piece(KERNELS / "bsdf_dispatch.cl")]
            defines += ["PROBE_DISPATCH", m.flag]
            mf = "microfacet.cl" in [f.name for f in m.deps] if microfacet is None else microfacet
        else:
            self.model, self.type_id, self.params = None, -1, tuple(params)
            self._check = check or (lambda mat, path: None)
            self._pack = pack or (lambda mat: [float(mat.params.get(k, 0.0)) for k in params])
            mf = bool(microfacet)
            files = ([("microfacet.cl", (HERE / "microfacet.cl").read_text())] if mf else []) + [
                (f"{name}.cl", source)]
            defines.append(f"PROBE_NAME={name}")
        if mf:
            defines.append("PROBE_MICROFACET")
        head = [(n, (KERNELS / n).read_text()) for n in ("real.cl", "frame.cl", "warp.cl", "hit.cl", "bsdf.cl")]
        parts = [("layout", layout.prelude())] + head + files + [("probe.cl", (HERE / "probe.cl").read_text())]
        for fname in transforms:
            if fname not in [n for n, _ in parts]:
                raise KeyError(f"transform for {fname!r}, which is not in the probe program")
        self.source = program.assemble([(n, transforms.get(n, lambda t: t)(t)) for n, t in parts])
        if precision == "f64":
            defines.append("REAL_FP64")
        self.options = [f"-D{d}" for d in defines] + (["-cl-single-precision-constant"] if precision == "f32" else [])
        self.microfacet = mf
        self.program, _ = program.build(self.dev, self.source, self.options)
        self._kernels: dict = {}

    @classmethod
    def from_source(cls, name: str, source: str, precision: str = "f32", **kw) -> "Probe":
        return cls(name, precision, source=source, **kw)

    # ------------------------------------------------------------------------------------------------------
    def record(self, albedo=0.5, **params) -> np.ndarray:
        """One material record, its parameters checked (InputError when out of range) and packed."""
        unknown = set(params) - set(self.params)
        if unknown:
            raise InputError(f"material.{sorted(unknown)[0]}", "unknown parameter",
                             "allowed: " + ", ".join(self.params))
        a = (albedo,) * 3 if np.ndim(albedo) == 0 else tuple(albedo)
        mat = _Mat(self.name, tuple(float(x) for x in a), dict(params))
        self._check(mat, "material")
        rec = np.zeros(layout.MATERIAL_STRIDE, np.float64)
        rec[0], rec[1:4] = self.type_id, mat.albedo
        p = self._pack(mat)
        rec[4:4 + len(p)] = p
        return rec

    def _buf(self, a, dtype=None):
        import pyopencl as cl

        a = np.ascontiguousarray(a, dtype or self.real)
        return cl.Buffer(self.dev.context, cl.mem_flags.READ_ONLY | cl.mem_flags.COPY_HOST_PTR, hostbuf=a)

    def _out(self, shape, dtype=None):
        import pyopencl as cl

        a = np.empty(shape, dtype or self.real)
        return a, cl.Buffer(self.dev.context, cl.mem_flags.WRITE_ONLY, max(a.nbytes, 4))

    def _run(self, kernel, n, args, outs):
        import pyopencl as cl

        if n == 0:
            return
        if kernel not in self._kernels:
            self._kernels[kernel] = cl.Kernel(self.program, kernel)
        self._kernels[kernel](self.dev.queue, (n,), None, *args, np.int32(n))
        for a, b in outs:
            cl.enqueue_copy(self.dev.queue, a, b)
        self.dev.queue.finish()

    @staticmethod
    def _dirs(*ws):
        ws = np.broadcast_arrays(*[np.asarray(w, np.float64) for w in ws])
        return [w.reshape(-1, 3) for w in ws], ws[0].shape[:-1]

    def eval(self, rec, wi, wo) -> np.ndarray:
        (wi, wo), shape = self._dirs(wi, wo)
        n = len(wi)
        f, fb = self._out((n, 3))
        self._run("probe_eval", n, [self._buf(rec), self._buf(wi), self._buf(wo), fb], [(f, fb)])
        return f.astype(np.float64).reshape(shape + (3,))

    def pdf(self, rec, wi, wo) -> np.ndarray:
        (wi, wo), shape = self._dirs(wi, wo)
        n = len(wi)
        p, pb = self._out(n)
        self._run("probe_pdf", n, [self._buf(rec), self._buf(wi), self._buf(wo), pb], [(p, pb)])
        return p.astype(np.float64).reshape(shape)

    def sample(self, rec, wo, u):
        """(wi, weight, pdf, flags) for ω_o and uniform numbers u (..., 3), as the tracer's bsdf_sample."""
        (wo, u), shape = self._dirs(wo, u)
        n = len(wo)
        # the numbers the device sees; a float64 u just below 1 would round to 1 in fp32, which the tracer's
        # generator never returns ([0, 1) at 24 bits), so u is kept at or below the largest float below 1
        u = np.minimum(np.asarray(u, np.float64).astype(self.real), np.nextafter(self.real(1), self.real(0)))
        wi, wib = self._out((n, 3))
        w, wb = self._out((n, 3))
        p, pb = self._out(n)
        fl, flb = self._out(n, np.int32)
        self._run("probe_sample", n, [self._buf(rec), self._buf(wo), self._buf(u), wib, wb, pb, flb],
                  [(wi, wib), (w, wb), (p, pb), (fl, flb)])
        return (wi.astype(np.float64).reshape(shape + (3,)), w.astype(np.float64).reshape(shape + (3,)),
                p.astype(np.float64).reshape(shape), fl.reshape(shape))

    def microfacet_terms(self, dist: int, alpha: float, m, w):
        """D(m) and G₁(w) from microfacet.cl."""
        if not self.microfacet:
            raise RuntimeError("this probe was built without microfacet.cl")
        (m, w), shape = self._dirs(m, w)
        n = len(m)
        d, db = self._out(n)
        g, gb = self._out(n)
        self._run("probe_microfacet", n, [np.int32(dist), self.real(alpha), self._buf(m), self._buf(w), db, gb],
                  [(d, db), (g, gb)])
        return d.astype(np.float64).reshape(shape), g.astype(np.float64).reshape(shape)


ONE_MINUS = {"f32": float(np.nextafter(np.float32(1), np.float32(0))), "f64": float(np.nextafter(1.0, 0.0))}
