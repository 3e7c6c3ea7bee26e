"""`mitsuba:VARIANT` — Mitsuba 3 (optional: `pip install 'fredholm[mitsuba]'`) on its CPU variants.

Variants: ``scalar_rgb``, ``scalar_spectral`` and ``llvm_ad_rgb`` (the default). ``llvm_ad_rgb`` JIT-compiles
through a system libLLVM: Dr.Jit 1.5 (Mitsuba 3.9) emits LLVM's ``fminimum`` intrinsic, which LLVM 14 and 15
cannot select on x86-64 (the process aborts with "LLVM ERROR: Cannot select … fminimum"), so it needs
libLLVM ≥ 16. On Debian 12: ``apt-get install libllvm19`` (package libllvm19, /usr/lib/x86_64-linux-gnu/
libLLVM.so.19.1, found without settings); elsewhere point ``DRJIT_LIBLLVM_PATH`` at a libLLVM.so. Because a
wrong libLLVM aborts the process, `available()` probes the variant in a child process first and, when it
fails, the variant is skipped with one line saying why.

Translation of a case's scene (`translate`): a neutral description (plain dicts, 4×4 matrices as lists) that
`to_mitsuba` turns into a Mitsuba scene dictionary and `to_xml` into a Mitsuba 3 XML file (written by
`fredholm export`, no Mitsuba needed for that):

| tracer | Mitsuba 3 |
|---|---|
| perspective camera (vertical fov) | `perspective`, `fov_axis` = y, `to_world` = look-at |
| orthographic camera (view_width) | `orthographic`, `to_world` = look-at · scale(view_width/2) |
| pixel = box-filtered mean | `hdrfilm` with a `box` reconstruction filter, `independent` sampler |
| sphere (inward: flip_normals) | `sphere` |
| disk, rectangle | `disk`, `rectangle` with `to_world` from the centre/normal or corner/edges |
| mesh | `ply` written through trimesh (vertices already transformed), `face_normals` |
| lambert albedo | `diffuse` reflectance (rgb) |
| uniform area emission | `area` emitter, radiance (rgb; in spectral variants an illuminant spectrum so that white stays white) |
| point light, constant environment | `point` (intensity), `constant` (radiance) |
| max_depth k (scattering events), roulette from rr_start | `path` max_depth k + 1 (Mitsuba counts the camera segment), rr_depth rr_start (both roulette right after the BSDF sample of the rr_start-th scattering event), wrapped in `moment` |

Not translated (the adapter reports them as skipped, with the reason): probe sensors (interior_cap,
interior_point, integrating_sphere, closed_box, bsdf_furnace, form_factors, mirror_sphere — Mitsuba's
`radiancemeter` is one ray per sensor and its `irradiancemeter` must be attached to a shape, so a probe set would
be one render per probe); the sphere's cap material (the integrating sphere's port) and the cap emission
profile (no per-region material or emission on one Mitsuba shape); two-sided emission; the BSDFs other than
Lambert (their parameterisations differ from Mitsuba's and only the probe case bsdf_furnace uses them).

Variance: Mitsuba's `moment` integrator writes, beside the RGB image, the first and second moments of the nested
integrator's samples in CIE XYZ (AOVs ``nested.X…`` and ``m2_nested.X…``). The per-sample variance of a pixel is
s² = n/(n − 1)·(m₂ − m₁²) from the luminance Y; it is the variance of every channel of a grey scene (all the
translated cases are grey) and is used for the three channels.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from reference_renderer.errors import InputError
from reference_renderer.moments import Moments
from reference_renderer.scene import Camera, Disk, Mesh, Probe, Rectangle, Scene, Sphere

from . import Adapter, Rendered

VARIANTS = ("scalar_rgb", "scalar_spectral", "llvm_ad_rgb")
LLVM_FIX = ("llvm_ad_rgb needs libLLVM >= 16 (Dr.Jit emits fminimum): on Debian 12 run `apt-get install libllvm19`, "
            "elsewhere set DRJIT_LIBLLVM_PATH to a libLLVM.so")


class NotTranslatable(Exception):
    """The scene uses something Mitsuba 3 has no equivalent for; the message says what."""


# ---------------------------------------------------------------------------------------------------------------
# Translation to a neutral description


def _unit(v):
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v)


def look_at(origin, target, up) -> np.ndarray:
    """Mitsuba's look-at frame as a 4×4 matrix: columns left, up', forward, origin."""
    o = np.asarray(origin, np.float64)
    d = _unit(np.asarray(target, np.float64) - o)
    left = np.cross(_unit(up), d)
    if np.linalg.norm(left) < 1e-12:
        raise NotTranslatable("the camera's up vector is parallel to its view direction")
    left = _unit(left)
    up2 = np.cross(d, left)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = left, up2, d, o
    return m


def _frame(n) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents t1, t2 with t1 × t2 = n (Duff et al. 2017, "Building an orthonormal basis, revisited")."""
    n = _unit(n)
    s = math.copysign(1.0, n[2])
    a = -1.0 / (s + n[2])
    b = n[0] * n[1] * a
    t1 = np.array([1.0 + s * n[0] * n[0] * a, s * b, -s * n[0]])
    t2 = np.array([b, s + n[1] * n[1] * a, -n[1]])
    return t1, t2


def _rgb(c) -> dict:
    return {"type": "rgb", "value": [float(x) for x in c]}


def _matrix(m) -> dict:
    return {"matrix": np.asarray(m, np.float64).tolist()}


def translate(scene: Scene, spp: int = 64, mesh_dir: str | os.PathLike | None = None,
              mesh_prefix: str = "mesh") -> dict:
    """The neutral description of `scene` (raises NotTranslatable). Meshes are written as PLY into mesh_dir
    (a temporary directory when None) and referenced by path relative to it (absolute when temporary)."""
    if isinstance(scene.sensor, Probe):
        raise NotTranslatable("probe sensor: Mitsuba's radiancemeter is one ray per sensor and its irradiancemeter "
                              "must be attached to a shape")
    c: Camera = scene.sensor
    d: dict = {"type": "scene"}
    it = scene.integrator
    nested = {"type": "path", "max_depth": it.max_depth + 1 if it.max_depth >= 0 else -1,
              # Mitsuba's path loop counts the vertices it has sampled a BSDF direction at and applies roulette once
              # that count reaches rr_depth, before tracing the new ray: our rr_start scattering events exactly
              "rr_depth": max(it.rr_start, 1) if it.rr == "throughput" else 1 << 30}
    d["integrator"] = {"type": "moment", "nested": nested}
    film = {"type": "hdrfilm", "width": c.width, "height": c.height, "pixel_format": "rgb", "rfilter": {"type": "box"}}
    sampler = {"type": "independent", "sample_count": int(spp)}
    frame = look_at(c.position, c.look_at, c.up)
    if c.type == "perspective":
        d["sensor"] = {"type": "perspective", "fov": float(c.fov), "fov_axis": "y", "to_world": _matrix(frame),
                       "film": film, "sampler": sampler}
    else:
        if c.width != c.height:
            raise NotTranslatable("orthographic camera with a non-square film")
        s = np.diag([c.view_width / 2, c.view_width / 2, 1.0, 1.0])
        d["sensor"] = {"type": "orthographic", "to_world": _matrix(frame @ s), "film": film, "sampler": sampler}
    for name, m in scene.materials.items():
        if m.type != "lambert":
            raise NotTranslatable(f"material {name!r}: BSDF {m.type} has no translation (only lambert)")
    tmp = mesh_dir is None
    if tmp:
        mesh_dir = tempfile.mkdtemp(prefix="fredholm-mitsuba-")
    mesh_dir = Path(mesh_dir)
    for i, sh in enumerate(scene.shapes):
        key = f"shape_{i:03d}"
        mat = scene.materials[sh.material]
        e: dict
        if isinstance(sh, Sphere):
            if sh.cap_material is not None:
                raise NotTranslatable(f"shapes[{i}]: the sphere's cap material has no Mitsuba equivalent")
            e = {"type": "sphere", "center": list(sh.center), "radius": float(sh.radius),
                 "flip_normals": sh.orientation == "inward"}
        elif isinstance(sh, Disk):
            t1, t2 = _frame(sh.normal)
            m = np.eye(4)
            m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = t1 * sh.radius, t2 * sh.radius, _unit(sh.normal), sh.center
            e = {"type": "disk", "to_world": _matrix(m)}
        elif isinstance(sh, Rectangle):
            u, v = np.asarray(sh.edge_u, float), np.asarray(sh.edge_v, float)
            m = np.eye(4)
            m[:3, 0], m[:3, 1], m[:3, 2] = u / 2, v / 2, _unit(np.cross(u, v))
            m[:3, 3] = np.asarray(sh.corner, float) + (u + v) / 2
            e = {"type": "rectangle", "to_world": _matrix(m)}
        elif isinstance(sh, Mesh):
            import trimesh

            tri = sh.triangles().reshape(-1, 3)
            faces = np.arange(len(tri)).reshape(-1, 3)
            tm = trimesh.Trimesh(vertices=tri, faces=faces, process=False)
            fname = f"{mesh_prefix}_{i:03d}.ply"
            mesh_dir.mkdir(parents=True, exist_ok=True)
            tm.export(str(mesh_dir / fname))
            e = {"type": "ply", "filename": str(mesh_dir / fname) if tmp else f"meshes/{fname}",
                 "face_normals": True}
        else:  # pragma: no cover - the scene model has no other shapes
            raise NotTranslatable(f"shapes[{i}]: unknown shape")
        e["bsdf"] = {"type": "diffuse", "reflectance": _rgb(mat.albedo)}
        if sh.emission is not None:
            em = sh.emission
            if em.profile != "uniform":
                raise NotTranslatable(f"shapes[{i}]: the {em.profile} emission profile has no Mitsuba equivalent")
            if em.two_sided:
                raise NotTranslatable(f"shapes[{i}]: two-sided emission (Mitsuba's area emitter is one-sided)")
            e["emitter"] = {"type": "area", "radiance": _rgb(em.radiance)}
        d[key] = e
    for i, p in enumerate(scene.point_lights):
        d[f"point_{i:03d}"] = {"type": "point", "position": list(p.position), "intensity": _rgb(p.intensity)}
    if scene.environment is not None:
        d["environment"] = {"type": "constant", "radiance": _rgb(scene.environment.radiance)}
    return d


def why_not(scene: Scene) -> str | None:
    """None when the scene translates, else the reason."""
    try:
        translate(scene, mesh_dir=tempfile.mkdtemp(prefix="fredholm-why-"))
    except NotTranslatable as exc:
        return str(exc)
    return None


# ---------------------------------------------------------------------------------------------------------------
# Mitsuba dictionary and XML


def to_mitsuba(desc: dict, base_dir: str | os.PathLike | None = None):
    """The Mitsuba scene dictionary (needs mitsuba with a variant set)."""
    import mitsuba as mi

    def conv(key, v):
        if isinstance(v, dict):
            if "matrix" in v and len(v) == 1:
                return mi.ScalarTransform4f(v["matrix"])
            if v.get("type") == "rgb":
                return {"type": "rgb", "value": v["value"]}
            return {k: conv(k, x) for k, x in v.items()}
        if key == "filename" and base_dir is not None and not os.path.isabs(v):
            return str(Path(base_dir) / v)
        return v

    return {k: conv(k, v) for k, v in desc.items()}


TAGS = {"perspective": "sensor", "orthographic": "sensor", "hdrfilm": "film", "independent": "sampler",
        "box": "rfilter", "sphere": "shape", "disk": "shape", "rectangle": "shape", "ply": "shape",
        "diffuse": "bsdf", "area": "emitter", "point": "emitter", "constant": "emitter", "path": "integrator",
        "moment": "integrator"}


def to_xml(desc: dict) -> str:
    """A Mitsuba 3 XML scene (version 3.0.0) of the neutral description."""
    from xml.sax.saxutils import quoteattr as q

    def num(x):
        return repr(float(x))

    def body(d: dict, indent: str) -> list[str]:
        out = []
        for k, v in d.items():
            if k == "type":
                continue
            if isinstance(v, dict) and "matrix" in v:
                vals = " ".join(num(x) for row in v["matrix"] for x in row)
                out.append(f'{indent}<transform name={q(k)}><matrix value="{vals}"/></transform>')
            elif isinstance(v, dict) and v.get("type") == "rgb":
                out.append(f'{indent}<rgb name={q(k)} value="{", ".join(num(x) for x in v["value"])}"/>')
            elif isinstance(v, dict):
                tag = TAGS[v["type"]]
                name = "" if tag in ("bsdf", "emitter", "film", "sampler", "rfilter", "sensor") or k.startswith(
                    ("shape_", "point_")) or k == "environment" else f" name={q(k)}"
                out.append(f"{indent}<{tag} type={q(v['type'])}{name}>")
                out += body(v, indent + "    ")
                out.append(f"{indent}</{tag}>")
            elif isinstance(v, bool):
                out.append(f'{indent}<boolean name={q(k)} value="{str(v).lower()}"/>')
            elif isinstance(v, int):
                out.append(f'{indent}<integer name={q(k)} value="{v}"/>')
            elif isinstance(v, float):
                out.append(f'{indent}<float name={q(k)} value="{num(v)}"/>')
            elif isinstance(v, str):
                out.append(f"{indent}<string name={q(k)} value={q(v)}/>")
            elif isinstance(v, (list, tuple)) and len(v) == 3:
                out.append(f'{indent}<point name={q(k)} x="{num(v[0])}" y="{num(v[1])}" z="{num(v[2])}"/>')
            else:  # pragma: no cover
                raise ValueError(f"cannot write {k}={v!r} as Mitsuba XML")
        return out

    lines = ['<?xml version="1.0" encoding="utf-8"?>',
             "<!-- written by `fredholm export`; render it with `mitsuba -m llvm_ad_rgb FILE.xml` -->",
             '<scene version="3.0.0">']
    lines += body(desc, "    ")
    lines.append("</scene>")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------------------------
# The adapter

_PROBE = """
import mitsuba as mi, numpy as np
mi.set_variant({variant!r})
s = mi.load_dict({{'type': 'scene', 'integrator': {{'type': 'path'}},
    'sensor': {{'type': 'perspective', 'film': {{'type': 'hdrfilm', 'width': 4, 'height': 4}},
               'sampler': {{'type': 'independent', 'sample_count': 2}}}},
    'sph': {{'type': 'sphere', 'flip_normals': True, 'bsdf': {{'type': 'diffuse'}},
            'emitter': {{'type': 'area', 'radiance': 1.0}}}}}})
print(float(np.array(mi.render(s)).mean()))
"""
_AVAILABLE: dict[str, tuple[bool, str]] = {}
_LAST_END = -math.inf  # perf_counter() at the end of this process's last Mitsuba render

# After a render Mitsuba's LLVM thread pool keeps spinning for about 10 ms per thread (0.02 CPU-s measured in the
# 0.3 s after a 64×64 render); a render of another renderer started at once ran a third slower (0.054 s against
# 0.040 s on the convex furnace). Timed renders of other renderers wait this long after one of Mitsuba's.
SETTLE_SECONDS = 0.2


def settle() -> None:
    """Wait until SETTLE_SECONDS have passed since this process's last Mitsuba render (no wait if none)."""
    left = _LAST_END + SETTLE_SECONDS - time.perf_counter()
    if left > 0:
        time.sleep(left)


def mitsuba_version() -> str | None:
    try:
        from importlib.metadata import version

        return version("mitsuba")
    except Exception:
        return None


class MitsubaAdapter(Adapter):
    def __init__(self, variant: str | None = None):
        variant = variant or "llvm_ad_rgb"
        if variant not in VARIANTS:
            raise InputError("--renderer", f"unknown Mitsuba variant {variant!r}",
                             "use mitsuba:scalar_rgb, mitsuba:scalar_spectral or mitsuba:llvm_ad_rgb")
        self.variant = variant
        self.name = f"mitsuba:{variant}"

    def available(self) -> tuple[bool, str]:
        if self.variant in _AVAILABLE:
            return _AVAILABLE[self.variant]
        if mitsuba_version() is None:
            res = (False, "mitsuba is not installed (pip install 'fredholm[mitsuba]')")
        else:
            try:
                p = subprocess.run([sys.executable, "-c", _PROBE.format(variant=self.variant)], capture_output=True,
                                   text=True, timeout=300)
                ok = p.returncode == 0
                last = (p.stderr.strip().splitlines() or ["no output"])[-1]
                if ok:
                    msg = ""
                elif "llvm" in self.variant and "LLVM" in p.stderr:
                    msg = LLVM_FIX
                else:
                    msg = f"{self.variant} cannot run: {last}"
                res = (ok, msg)
            except subprocess.TimeoutExpired:
                res = (False, f"{self.variant}: the probe render timed out")
        _AVAILABLE[self.variant] = res
        return res

    def translate(self, case: str, params: dict) -> dict:
        import analytic_cases

        return translate(analytic_cases.get(case).scene(**params))

    def render(self, case: str, params: dict, spp: int, seed: int, precision: str = "f32",
               warmup: bool = False) -> Rendered:
        import analytic_cases

        ok, why = self.available()
        if not ok:
            raise NotTranslatable(why)
        import mitsuba as mi

        mi.set_variant(self.variant)
        scene = analytic_cases.get(case).scene(**params)
        t0 = time.perf_counter()
        desc = translate(scene, spp)
        ms = mi.load_dict(to_mitsuba(desc))
        build = time.perf_counter() - t0
        if warmup:  # JIT-compile the kernels once (llvm): counted as build time, like PoCL's first launch
            t0 = time.perf_counter()
            mi.render(ms, seed=(seed + 0x9E3779B9) % 2 ** 32, spp=spp)
            build += time.perf_counter() - t0
        t0 = time.perf_counter()
        img = mi.render(ms, seed=seed, spp=spp)
        np.asarray(img)  # forces evaluation in the JIT variants
        seconds = time.perf_counter() - t0
        global _LAST_END
        _LAST_END = time.perf_counter()
        bm = dict(ms.sensors()[0].film().bitmap().split())
        rgb = np.asarray(bm["<root>"], np.float64)[..., :3]
        m1 = np.asarray(bm["nested"], np.float64)[..., 1]
        m2 = np.asarray(bm["m2_nested"], np.float64)[..., 1]
        n = float(spp)
        var = np.maximum(m2 - m1 * m1, 0.0) * n / max(n - 1, 1)
        shape = rgb.shape
        nan = np.isnan(rgb).astype(np.uint64)
        inf = np.isinf(rgb).astype(np.uint64)
        M2 = np.repeat((var * (n - 1))[..., None], 3, -1)
        mom = Moments(np.full(shape, spp, np.uint64), rgb, M2, nan, inf)
        npix = shape[0] * shape[1]
        return Rendered(mom, seconds, build, {"renderer": "mitsuba", "variant": self.variant,
                                              "mitsuba_version": mitsuba_version(), "precision": "f32",
                                              "samples_per_second": npix * spp / seconds if seconds > 0 else None,
                                              "integrator": desc["integrator"]})
