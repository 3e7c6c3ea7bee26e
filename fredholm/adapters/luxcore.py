r"""`luxcore[:SETTINGS]` — LuxCoreRender through pyluxcore (optional: `pip install -e '.[luxcore]'`, `make luxcore`).

Each render runs in a child process (fredholm/adapters/luxcore_child.py: numpy and pyluxcore only), so that a
crash of LuxCore, or of its log handler at exit, fails one row instead of the run. The scene is the neutral
description of fredholm/adapters/scene_export.py (every shape a triangle mesh) mapped onto LuxCore's properties:

| tracer | LuxCore 2.11 |
|---|---|
| perspective camera (vertical fov) | `perspective`, `fieldofview` over the film's shorter side (converted) |
| orthographic camera (view_width) | `orthographic`, `screenwindow` = ±view_width/2 × ±view_height/2 |
| pixel = box-filtered mean | `film.filter.type` BOX, `film.filter.width` 0.5 (a 1-pixel box), RANDOM sampler |
| shapes | meshes (Scene.DefineMesh), the neutral description's triangles (icospheres, polygons) |
| lambert | `matte`, kd = ρ (LuxCore's matte is Lambertian, on both sides) |
| uniform area emission (one-sided) | the material's `emission` (LuxCore's triangle lights emit on the geometric front) |
| two-sided emission | two back-to-back copies EMITTER_GAP · (scene size) apart, each one-sided |
| constant environment | `constantinfinite`, color = L_env, gain 1 |
| a spectrum | linear sRGB by the tracer's own reduction (scene_export.to_rgb); the case's `expected_reduced` |
| max_depth k, roulette | `path.pathdepth.total` = k + 1 (and diffuse/glossy/specular the same); k = −1: UNBOUNDED_DEPTH |

Settings (`luxcore:KEY=VALUE:…`): `replicas=R` (default REPLICAS = 16: per-pixel variance from R
independent renders, fredholm/replicas.py; `replicas=1` turns it off and leaves the between-pixel spread),
`sampler=RANDOM|SOBOL|METROPOLIS` (default RANDOM, independent samples), `rrdepth=D` and `rrcap=C` (LuxCore's
roulette: from depth D on, a path survives with probability clamp(throughput, C, 1); default 3 and 0.5, LuxCore's
own), `lightstrategy=…` (default LOG_POWER, LuxCore's). Every setting that changes the estimator is set
explicitly and recorded in Rendered.info["settings"]: depth limits, roulette, variance clamping (off), the
filter, the sampler, light tracing (path.hybridbackforward, off), the seed.

Sample counts. LuxCore's batch.haltspp is a target checked between passes: the pixels get uneven counts (147 to
375 for a 256-spp target, measured), so n is read per pixel from the SAMPLECOUNT output and each pixel's mean is
the film's RGB (with a 1-pixel box every sample has weight 1). LuxCore gives no per-pixel variance.

Finding: LuxCore's image lies one pixel row low (LuxCore 2.11.2, every camera; not compensated here). Its cameras
flip the continuous film coordinate with the integer formula, Pras.y = filmHeight − filmY − 1
(src/slg/cameras/orthographic.cpp, perspective.cpp), while PathTracer::GenerateEyeRay puts pixel j's samples at
filmY ∈ [j, j + 1) (pixel centre j + ½, a BOX of width 0.5 being one pixel wide): row j shows raster
(H − 2 − j, H − 1 − j] instead of [H − 1 − j, H − j), the screen window one pixel height above its own; columns
(Pras.x = filmX) are right. It shows where an image has structure: convex_furnace's rows are biased locally
(upper rim brighter, lower rim darker, the whole image unchanged). Evidence, convex_furnace at its defaults
(32 × 32, ρ = 0.6, L_env = 1.5), 16 replicas × 16384 spp (RANDOM sampler, roulette depth 3 cap 0.5): against the
exact coverage of the icosphere sent, rim pixels of rows 3–4 from the top are +0.28 bright (t in the
millions: their expected value is L_env with no variance) and rows 27–28 −0.12 to −0.31 (t down to −439); the
same 560 rim pixels against the expected image moved one row down give max |t| 3.6 (15 dof, min p 2.4e-3 over
560), mean t² 1.18 (Student t₁₅: 1.15), and the whole image −0.003 %. A pixel-aligned black square renders
exactly one row low (tests/test_luxcore.py, test_finding_luxcore_image_lies_one_pixel_row_low).

Not translated (`why_not`): what scene_export cannot carry (motion, L_e(t), cap emission or ports), probes
(LuxCore renders cameras only), point lights, and every material but lambert (LuxCore's roughmatte, metal2,
glass and roughglass are their own models: metal2 and roughglass on Schlick's microfacet distribution, not
fredholm's GGX/Beckmann; no expected value for them is computed yet), and closed forms that do not survive the
tessellation (scene_export.expected).
"""

from __future__ import annotations

import json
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

from . import scene_export as se
from .base import Adapter, NotTranslatable, Rendered, Request

EXTRA_FIX = "pip install -e '.[luxcore]' (or make luxcore)"
EMITTER_GAP = 1e-5
# a path length LuxCore stops at for an unbounded case: its truncation ρ^(D+1) is below 1e-20 for ρ ≤ 0.95
UNBOUNDED_DEPTH = 1024
DEFAULTS = {"sampler": "RANDOM", "rrdepth": 3, "rrcap": 0.5, "lightstrategy": "LOG_POWER"}
# replicas per render by default (fredholm/replicas.py says why 16: DEFAULT_REPLICAS there)
REPLICAS = 16
SAMPLERS = ("RANDOM", "SOBOL", "METROPOLIS")
MATERIALS = ("lambert",)
CHILD = Path(__file__).with_name("luxcore_child.py")
TIMEOUT = 3600


def luxcore_version() -> str | None:
    try:
        from importlib.metadata import version

        return version("pyluxcore")
    except Exception:
        return None


def parse_settings(arg: str | None) -> dict:
    """`replicas=16:sampler=SOBOL` → {"replicas": 16, "sampler": "SOBOL", …} over DEFAULTS."""
    out = dict(DEFAULTS, replicas=REPLICAS)
    fix = "write luxcore[:replicas=R][:sampler=RANDOM|SOBOL|METROPOLIS][:rrdepth=D][:rrcap=C][:lightstrategy=S]"
    for part in [x for x in (arg or "").split(":") if x]:
        key, eq, val = part.partition("=")
        if not eq or key not in out:
            raise InputError("--renderer", f"luxcore setting {part!r} is not KEY=VALUE of a known key", fix)
        try:
            if key in ("replicas", "rrdepth"):
                v = int(val)
                if v < (1 if key == "replicas" else 0):
                    raise ValueError
            elif key == "rrcap":
                v = float(val)
                if not 0 < v <= 1:
                    raise ValueError
            else:
                v = val.upper()
                if key == "sampler" and v not in SAMPLERS:
                    raise ValueError
        except ValueError:
            raise InputError("--renderer", f"luxcore setting {part!r}: bad value", fix) from None
        out[key] = v
    return out


def srgb_to_xyz() -> np.ndarray:
    """The inverse of the tracer's XYZ → linear sRGB matrix (spectra.xyz_to_srgb_matrix, colour-science's)."""
    from reference_renderer import spectra

    return np.linalg.inv(spectra.xyz_to_srgb_matrix())


def _vec(v) -> str:
    return " ".join(repr(float(x)) for x in v)


def _rgb(value, what: str, role: str) -> tuple[float, float, float]:
    c = se.to_rgb(value, role)
    if any(not math.isfinite(x) or x < 0 for x in c):
        raise NotTranslatable(f"{what}: its linear sRGB {tuple(round(x, 4) for x in c)} has a negative channel "
                              "(LuxCore's colours are non-negative)")
    return c


def depth_of(max_depth: int) -> int:
    """LuxCore's path.pathdepth.total for fredholm's max_depth: LuxCore counts the camera ray's vertex too."""
    return UNBOUNDED_DEPTH if max_depth < 0 else max_depth + 1


def translate(ex: se.Export, settings: dict, spp: int, seed: int) -> dict:
    """The job: LuxCore scene and config properties (text), and the meshes (name → (vertices, faces))."""
    if not isinstance(ex.sensor, se.View):
        raise NotTranslatable("probes: LuxCore renders camera images only (no radiance or irradiance sensor)")
    if ex.point_lights:
        raise NotTranslatable("point lights: not mapped to LuxCore yet (no translatable case has one with a camera)")
    for name, m in ex.materials.items():
        if m.model not in MATERIALS:
            raise NotTranslatable(f"material {name!r}: {m.model}: LuxCore's own models (roughmatte, metal2 and "
                                  "roughglass on Schlick's distribution, glass) have no expected value computed "
                                  "yet")
    v = ex.sensor
    lines = []
    if v.kind == "perspective":
        fov = v.fov_y if v.width >= v.height else math.degrees(
            2 * math.atan(math.tan(math.radians(v.fov_y) / 2) * v.width / v.height))
        lines += ['scene.camera.type = "perspective"', f"scene.camera.fieldofview = {fov!r}"]
    else:
        hw = v.view_width / 2
        hh = hw * v.height / v.width
        lines += ['scene.camera.type = "orthographic"', f"scene.camera.screenwindow = {-hw!r} {hw!r} {-hh!r} {hh!r}"]
    lines += [f"scene.camera.lookat.orig = {_vec(v.origin)}", f"scene.camera.lookat.target = {_vec(v.origin + v.forward)}",
              f"scene.camera.up = {_vec(v.up)}", "scene.camera.shutteropen = 0", "scene.camera.shutterclose = 0"]
    meshes = {}
    used = {}
    for i, sh in enumerate(ex.shapes):
        m = ex.materials[sh.material]
        key = (sh.material, None if sh.emission is None else sh.emission.radiance)
        mat = used.get(repr(key))
        if mat is None:
            mat = f"m{len(used):03d}"
            used[repr(key)] = mat
            lines += [f'scene.materials.{mat}.type = "matte"',
                      f"scene.materials.{mat}.kd = {_vec(_rgb(m.albedo, f'material {sh.material!r}', 'reflectance'))}"]
            if sh.emission is not None:
                le = _rgb(sh.emission.radiance, f"shapes[{i}].emission.radiance", "emission")
                lines += [f"scene.materials.{mat}.emission = {_vec(le)}",
                          f"scene.materials.{mat}.emission.gain = 1 1 1",
                          f"scene.materials.{mat}.emission.power = 0",
                          f"scene.materials.{mat}.emission.efficency = 0"]
        copies = [(sh.vertices, sh.faces)]
        if sh.emission is not None and sh.emission.two_sided:
            # the back copy: reversed winding, moved back along the face normals by the gap (flat shapes only)
            n = sh.face_normals
            if not np.allclose(n, n[0], atol=1e-9):
                raise NotTranslatable(f"shapes[{i}]: two-sided emission on a curved shape (LuxCore's emission is "
                                      "one-sided; only flat shapes are doubled back to back)")
            copies.append((sh.vertices - EMITTER_GAP * ex.size * n[0], sh.faces[:, ::-1]))
        for j, (vv, ff) in enumerate(copies):
            name = f"s{i:03d}_{j}"
            meshes[name] = (np.asarray(vv, np.float64), np.ascontiguousarray(ff, np.int64))
            lines += [f'scene.objects.{name}.shape = "{name}"', f'scene.objects.{name}.material = "{mat}"']
    if ex.environment is not None:
        lines += ['scene.lights.env.type = "constantinfinite"',
                  f"scene.lights.env.color = {_vec(_rgb(ex.environment, 'environment.radiance', 'emission'))}",
                  "scene.lights.env.gain = 1 1 1"]
    depth = depth_of(ex.max_depth)
    # the roulette: LuxCore's own (from rrdepth on, survival clamp(throughput, rrcap, 1)); fredholm's rr_start and
    # rr off are not mapped, since roulette keeps the expectation; with rr off and a finite depth, rrdepth is the
    # depth itself (no roulette)
    rrdepth = depth + 1 if ex.rr == "off" else settings["rrdepth"]
    cfg = {"renderengine.type": '"PATHCPU"', "renderengine.seed": str(1 + seed % (2 ** 31 - 2)),
           "sampler.type": f'"{settings["sampler"]}"', "film.width": str(v.width), "film.height": str(v.height),
           "film.filter.type": '"BOX"', "film.filter.width": "0.5",
           "path.pathdepth.total": str(depth), "path.pathdepth.diffuse": str(depth),
           "path.pathdepth.glossy": str(depth), "path.pathdepth.specular": str(depth),
           "path.russianroulette.depth": str(rrdepth), "path.russianroulette.cap": repr(float(settings["rrcap"])),
           "path.clamping.variance.maxvalue": "0", "path.forceblackbackground.enable": "0",
           "path.hybridbackforward.enable": "0", "lightstrategy.type": f'"{settings["lightstrategy"]}"',
           "batch.haltspp": str(int(spp)), "batch.halttime": "0",
           "film.imagepipelines.0.0.type": '"NOP"',
           "film.outputs.0.type": '"RGB"', "film.outputs.0.filename": '"rgb.exr"',
           "film.outputs.1.type": '"SAMPLECOUNT"', "film.outputs.1.filename": '"n.exr"'}
    return {"scene": "\n".join(lines) + "\n", "config": "\n".join(f"{k} = {x}" for k, x in cfg.items()) + "\n",
            "meshes": meshes, "settings": {k: x.strip('"') for k, x in cfg.items() if not k.startswith("film.outputs")}}


def run_job(job: dict, t0: float | None = None) -> tuple[np.ndarray, np.ndarray, float, str, float]:
    """Render a `translate` job in the child: (RGB (H, W, 3) float64 and SAMPLECOUNT (H, W), both with rows from
    the top as the tracer's; the render seconds; LuxCore's version; the seconds since t0 spent writing the job).
    A failed child is a RuntimeError with the last lines of its output and LuxCore's log."""
    t0 = time.perf_counter() if t0 is None else t0
    with tempfile.TemporaryDirectory(prefix="fredholm-luxcore-") as d:
        files = {}
        for name, (vv, ff) in job["meshes"].items():
            np.savez(Path(d) / f"{name}.npz", vertices=vv, faces=ff)
            files[name] = f"{name}.npz"
        (Path(d) / "job.json").write_text(json.dumps({"scene": job["scene"], "config": job["config"],
                                                      "meshes": files}))
        build = time.perf_counter() - t0
        env = dict(os.environ, PYTHONNOUSERSITE="1")
        p = subprocess.run([sys.executable, str(CHILD), d], capture_output=True, text=True, timeout=TIMEOUT,
                           env=env)
        out = Path(d) / "out.npz"
        if p.returncode != 0 or not out.is_file():
            log = (Path(d) / "luxcore.log").read_text(errors="replace") if (Path(d) / "luxcore.log").is_file() else ""
            last = [x for x in (p.stderr + "\n" + log).splitlines() if x.strip()][-3:]
            raise RuntimeError(f"the LuxCore child exited with {p.returncode}: " + " | ".join(last))
        r = np.load(out)
        rgb, n, seconds = np.asarray(r["rgb"], np.float64), np.asarray(r["n"]), float(r["seconds"])
        version = str(r["version"])
    # LuxCore's film rows run from the bottom; the tracer's from the top
    return rgb[::-1], n[::-1], seconds, version, build


def why_not(scene) -> str | None:
    why = se.why_not(scene)
    if why:
        return why
    try:
        translate(se.export(scene), DEFAULTS, 4, 1)
    except NotTranslatable as exc:
        return str(exc)
    return None


class LuxCoreAdapter(Adapter):
    """PATHCPU in a child process; no per-pixel variance (`replicas` renders give it, fredholm/replicas.py)."""

    def __init__(self, arg: str | None = None):
        self.settings = parse_settings(arg)
        self.replicas = self.settings["replicas"] if self.settings["replicas"] > 1 else None
        self.name = "luxcore" + (f":{arg}" if arg else "")
        self._ex: dict = {}

    def available(self) -> tuple[bool, str]:
        if luxcore_version() is None:
            return False, f"pyluxcore is not installed ({EXTRA_FIX})"
        return True, ""

    def _export(self, case: str, params: dict) -> tuple[se.Export, np.ndarray]:
        import analytic_cases

        key = (case, json.dumps(params, sort_keys=True, default=str))
        if key not in self._ex:
            mod = analytic_cases.get(case)
            ex = se.export(mod.scene(**params))
            translate(ex, self.settings, 4, 1)
            if mod.expected_reduced is not None:
                e = mod.expected_reduced(lambda s, role: np.asarray(se.to_rgb(s, role)), **params)
                e = e @ srgb_to_xyz().T if mod.spectral else e
            else:
                e = se.expected(case, params, ex)
            self._ex[key] = (ex, e)
        return self._ex[key]

    def translate(self, case: str, params: dict) -> dict:
        ex, _ = self._export(case, params)
        return translate(ex, self.settings, 4, 1)

    def expected(self, case: str, params: dict) -> np.ndarray:
        return self._export(case, params)[1]

    def model_definition(self, case: str, params: dict) -> str:
        import analytic_cases

        mod = analytic_cases.get(case)
        how = se.mesh_note(case) or "the case's closed form (its meshes are exact)"
        if mod.expected_reduced is not None:
            how += "; spectra reduced to linear sRGB by the tracer's rule (scene_export.to_rgb), judged in XYZ"
        return "LuxCore matte = Lambert; " + how

    def render_request(self, req: Request) -> Rendered:
        import analytic_cases

        if req.samples is not None and req.samples[0] != 0:
            raise NotImplementedError(f"{self.name} renders [0, spp) only, not the sample range {req.samples}")
        if not req.count:
            raise InputError("--spp", f"{self.name} needs a sample count", "give the request spp")
        ok, why = self.available()
        if not ok:
            raise NotTranslatable(why)
        mod = analytic_cases.get(req.case)
        ex, _ = self._export(req.case, dict(req.params))
        t0 = time.perf_counter()
        job = translate(ex, self.settings, req.count, req.seed)
        rgb, n, seconds, version, build = run_job(job, t0)
        if mod.spectral:   # judged in XYZ (the case's channels)
            rgb = rgb @ srgb_to_xyz().T
        nn = np.repeat(n[..., None], 3, -1).astype(np.uint64)
        nan = np.isnan(rgb).astype(np.uint64)
        inf = np.isinf(rgb).astype(np.uint64)
        mom = Moments(nn, rgb, np.full(rgb.shape, np.nan), nan, inf)
        npix = rgb.shape[0] * rgb.shape[1]
        return Rendered(mom, seconds, build, {
            "renderer": "luxcore", "luxcore_version": version, "precision": "f32",
            "samples_per_second": float(n.sum()) / seconds if seconds > 0 else None,
            "spp_target": int(req.count), "spp_min": int(n.min()), "spp_max": int(n.max()),
            "spp_mean": float(n.sum()) / npix, "settings": job["settings"],
            "depth_mapping": "path.pathdepth.total = max_depth + 1" + (
                f" (unbounded: {UNBOUNDED_DEPTH})" if ex.max_depth < 0 else ""),
            "model": self.model_definition(req.case, dict(req.params))})
