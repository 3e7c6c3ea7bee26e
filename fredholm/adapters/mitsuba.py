"""`mitsuba:VARIANT` — Mitsuba 3 (optional: `pip install 'fredholm[mitsuba]'`) on its CPU variants.

Variants: ``scalar_rgb``, ``scalar_spectral`` and ``llvm_ad_rgb`` (the default). ``llvm_ad_rgb`` JIT-compiles
through a system libLLVM: Dr.Jit 1.5 (Mitsuba 3.9) emits LLVM's scalar ``fminimum`` intrinsic, which LLVM 14, 15
and 16 (measured: 16.0.6) cannot select on x86-64 (the process aborts with "LLVM ERROR: Cannot select …
fminimum"); LLVM 19 can. On Debian 12: ``apt-get install libllvm19`` (package libllvm19, /usr/lib/x86_64-linux-gnu/
libLLVM.so.19.1, found without settings); elsewhere point ``DRJIT_LIBLLVM_PATH`` at a libLLVM.so ≥ 19. Because a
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
| sphere (inward: flip_normals) | `sphere`; with a cap (emission or port material): `to_world` turning z onto the cap axis |
| sphere cap emission / cap material | a `checkerboard` texture over (u, v) = (φ/2π, θ/π) whose to_uv puts the cap in color0 |
| disk, rectangle | `disk`, `rectangle` with `to_world` from the centre/normal or corner/edges |
| two-sided emission (disk, rectangle) | two back-to-back copies EMITTER_GAP apart, each one-sided |
| mesh | `ply` written through trimesh (vertices already transformed), `face_normals` |
| radiance probe | a `radiancemeter` (1×1 film), one sensor of the scene each |
| irradiance probe | an `irradiancemeter` on a null-BSDF disk of PROBE_RADIUS at the point, one scene per probe |
| lambert, mirror, conductor (rough), dielectric | `twosided` `diffuse`, `conductor`, `roughconductor` (GGX/Beckmann, visible normals); `dielectric` |
| rough_dielectric α, η (η ≠ 1), tint | `roughdielectric` GGX, alpha α, int_ior η, ext_ior 1, visible normals; a tint as specular_reflectance and specular_transmittance (both lobes, as ours) |
| uniform area emission | `area` emitter, radiance (rgb; `uniform`/`irregular` spectra in scalar_spectral, XYZ film) |
| a spectrum in an RGB variant | Mitsuba's own RGB-mode reduction (`rgb_mode_reduction`: the sRGB its XML parser gives a `<spectrum>`), XYZ film |
| point light, constant environment | `point` (intensity), `constant` (radiance) |
| max_depth k (scattering events), roulette from rr_start | `path` max_depth k + 1 (Mitsuba counts the camera segment), rr_depth rr_start (both roulette right after the BSDF sample of the rr_start-th scattering event), wrapped in `moment` |

Not translated (`why_not`, `fredholm coverage` gives the reason per case): motion blur and L_e(t) (Mitsuba 3 has
neither), irradiance probes lit by a point light (no light connection at
Mitsuba's sensor), Oren–Nayar, Phong and the compensated conductor (no Mitsuba 3 plugin), the rough dielectric
at η = 1 (roughdielectric refuses int_ior = ext_ior). Where Mitsuba's model is not ours (the separable Smith G of
roughconductor and roughdielectric) `expected` gives the value for Mitsuba's definition and `model_definition`
says which was judged. A
spectral scene in an RGB variant is judged against Mitsuba's RGB-mode reduction of its spectra (the case's
``expected_reduced``: its closed form per sRGB channel), not our per-wavelength answer.

Variance: Mitsuba's `moment` integrator writes, beside the RGB image, the first and second moments of the nested
integrator's samples in CIE XYZ (AOVs ``nested.X…`` and ``m2_nested.X…``). The per-sample variance of a pixel is
s² = n/(n − 1)·(m₂ − m₁²) from the luminance Y; it is the variance of every channel of a grey scene (all the
RGB cases are grey) and is used for the three channels; an XYZ film (scalar_spectral, and the RGB variants for
scenes with spectra) takes each channel's own.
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
from reference_renderer.scene import Camera, Probe, Scene

from .base import Adapter, NotTranslatable, Rendered, Request
from .scene_export import NotExportable, look_at, scene_size, tangent_frame, unit

VARIANTS = ("scalar_rgb", "scalar_spectral", "llvm_ad_rgb")
LLVM_FIX = ("llvm_ad_rgb needs a libLLVM that selects fminimum (19 does; 14 to 16 abort): on Debian 12 run "
            "`apt-get install libllvm19`, elsewhere set DRJIT_LIBLLVM_PATH to a libLLVM.so >= 19")


# ---------------------------------------------------------------------------------------------------------------
# Translation to a neutral description


def _rgb(c) -> dict:
    return {"type": "rgb", "value": [float(x) for x in c]}


def _matrix(m) -> dict:
    return {"matrix": np.asarray(m, np.float64).tolist()}


# Probes. A radiance probe is a `radiancemeter` (one ray origin and direction, a 1×1 film); an irradiance probe is
# an `irradiancemeter`, which Mitsuba attaches to a shape and which measures the mean irradiance over it: here a
# disk of radius PROBE_RADIUS · (scene size) at the probe point, facing the probe normal, lifted off the point by
# the same length along the normal (a probe on a wall must not coincide with it) and given the `null` BSDF (paths
# pass through it). Its error is the irradiance's variation over the disk and the lift, O(r ∇E), about 1e-6 of E
# in these cases, far below any budget's detectable bias; the disk's area (≈ 3e-12 of the scene's) is what a path
# can hit. Each probe is a sensor of the one scene, rendered by `mi.render(scene, sensor=i)`.
PROBE_RADIUS = 1e-6
# Two-sided emission (Mitsuba's `area` emitter emits on the front only): two copies of the shape, front to back,
# EMITTER_GAP · (scene size) apart, each emitting on its own front; each hides the other from its side.
EMITTER_GAP = 1e-5
# The cap of a sphere (emission or material): a `checkerboard` texture over the sphere's (u, v) = (φ/2π, θ/π),
# θ from the local z axis (Mitsuba's sphere.cpp). to_uv maps u to 0.25 and v affinely so that v < v_c falls in
# [0, 0.5) (color0) and v ≥ v_c in [0.5, 1) (color1); the sphere's to_world turns local z onto the cap axis.


def _cap_texture(inside, outside, axis_cos: float) -> dict:
    """The checkerboard that is `inside` where cos θ ≥ axis_cos (θ from the sphere's local z), else `outside`."""
    vc = math.acos(max(-1.0, min(1.0, axis_cos))) / math.pi
    s = 0.49 / max(vc, 1.0 - vc)
    return {"type": "checkerboard", "color0": inside, "color1": outside,
            "to_uv": {"matrix3": [[0.0, 0.0, 0.25], [0.0, s, 0.5 - s * vc], [0.0, 0.0, 1.0]]}}


def _z_to(axis) -> np.ndarray:
    """A rotation (4×4) taking local z onto `axis`."""
    t1, t2 = tangent_frame(axis)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2] = t1, t2, unit(axis)
    return m


def _knots(c) -> tuple[list[float], list[float]]:
    """A spectrum's nodes as Mitsuba's knots: increasing (a jump, i.e. a repeated wavelength, opens over 1e-4 nm)
    and covering [360, 830] nm (ours continue their end values outside their nodes, Mitsuba's are 0 there)."""
    from reference_renderer.spectra import LAMBDA_MAX, LAMBDA_MIN

    w, v = [float(x) for x in c.wavelengths], [float(x) for x in c.values]
    if len(w) == 1:
        return [LAMBDA_MIN, LAMBDA_MAX], [v[0], v[0]]
    for i in range(1, len(w)):   # a jump (a repeated wavelength): Mitsuba's knots must increase
        if w[i] <= w[i - 1]:
            w[i] = w[i - 1] + 1e-4
    if w[0] > LAMBDA_MIN:
        w, v = [LAMBDA_MIN] + w, [v[0]] + v
    if w[-1] < LAMBDA_MAX:
        w, v = w + [LAMBDA_MAX], v + [v[-1]]
    return w, v


def _colour(c, spectral: bool, what: str, role: str = "reflectance") -> dict:
    """A grey, RGB or spectral value. Spectral variants take grey values as `uniform` spectra and spectra as
    `irregular`. RGB variants reduce a spectrum to sRGB by Mitsuba's own rule for a ``<spectrum>`` of an XML scene
    in RGB mode (`rgb_mode_reduction`; role "reflectance" or "emission"); in the neutral description it is kept
    as its knots (type ``srgb_of``) so that `to_mitsuba` reduces it with Mitsuba's own function and `to_xml`
    writes the ``<spectrum>`` Mitsuba's parser reduces."""
    from reference_renderer.spectra import Spectrum

    if isinstance(c, Spectrum):
        if spectral:
            if len(set(c.values)) == 1:
                return {"type": "uniform", "value": float(c.values[0])}
            w, v = _knots(c)
            return {"type": "irregular", "wavelengths": ", ".join(repr(x) for x in w),
                    "values": ", ".join(repr(x) for x in v)}
        if role == "reflectance" and len(set(c.values)) == 1:   # Mitsuba's table: a constant reflectance is uniform
            return {"type": "uniform", "value": float(c.values[0])}
        w, v = _knots(c)
        return {"type": "srgb_of", "wavelengths": w, "values": v, "role": role}
    c = [float(x) for x in c]
    if spectral:
        if len(set(c)) > 1:
            raise NotTranslatable(f"{what} is a colour: its RGB upsampling in a spectral variant is not our spectrum")
        return {"type": "uniform", "value": c[0]}
    return _rgb(c)


# Mitsuba's RGB-mode reduction of a spectrum (its documentation, "Spectra", the tables of the plugins a
# <spectrum> becomes: in RGB mode an `srgb` spectrum for reflectance and emission alike, except a constant
# reflectance, which stays `uniform`; the value is spectrum_list_to_srgb of include/mitsuba/core/spectrum.h, with
# D65 included for reflectances and the result clamped to [0, 1] ("bounded"), and without D65 for emission,
# negative channels clamped to 0). The rule, as measured against mi.spectrum_list_to_srgb of Mitsuba 3.9.1
# (tests/test_mitsuba_translation.py): a 1000-point sum over λ_i = 360 + 470 i/999 nm of the spectrum's linear
# interpolant (0 outside its knots) times the CIE 1931 x̄ȳz̄ table at 5 nm, linearly interpolated (times D65 at 5 nm,
# linearly interpolated, / 98.9974 for a reflectance), times 470/1000/106.7503, then Mitsuba's XYZ → sRGB matrix.
# It is a Riemann sum, not the integral: a grey reflectance 1 reduces to (0.99898, 0.99887, 0.99880), not white.
MI_XYZ_TO_SRGB = np.array([[3.240479, -1.537150, -0.498535], [-0.969256, 1.875991, 0.041556],
                           [0.055648, -0.204043, 1.057311]])
MI_SRGB_TO_XYZ = np.array([[0.412453, 0.357580, 0.180423], [0.212671, 0.715160, 0.072169],
                           [0.019334, 0.119193, 0.950227]])
MI_CIE_Y_NORMALIZATION = 1.0 / 106.7502593994140625
MI_CIE_D65_NORMALIZATION = 1.0 / 98.99741751876255


def _mi_tables() -> tuple[np.ndarray, np.ndarray]:
    """(x̄ȳz̄ (95, 3), D65 (95,)) at Mitsuba's 5-nm nodes over [360, 830]: the CIE 1931 table (every fifth node of
    colour-science's 1-nm table, the values of Mitsuba's cie1931_tbl) and CIE D65 (colour-science's CIE D series
    at the D65 chromaticity, Mitsuba's d65_table: relative power, 100 at 560 nm)."""
    from reference_renderer import spectra

    _, vals = spectra.cmf_table()
    c = spectra._colour()
    d = c.SDS_ILLUMINANTS["D65"]
    # colour's tabulated D65 stops at 780 nm; CIE's table goes on to 830 nm with the D series at 6504 K (6500 K
    # in the old radiation constant c2 = 1.4380e-2 m K, rescaled to 1.4388e-2), which gives it to its 4 decimals
    ds = c.sd_CIE_illuminant_D_series(c.temperature.CCT_to_xy_CIE_D(6500 * 1.4388 / 1.4380))
    lam = np.arange(360.0, 831.0, 5.0)
    d65 = np.array([float(d[x]) if x <= 780 else float(ds[x]) for x in lam])
    return np.asarray(vals[::5], np.float64), d65


def rgb_mode_reduction(c, role: str) -> np.ndarray:
    """The linear sRGB Mitsuba's RGB variants give the spectrum `c` as a reflectance or an emission (float64; the
    rule above). A constant reflectance is its value (Mitsuba's `uniform`)."""
    if role == "reflectance" and len(set(c.values)) == 1:
        return np.full(3, float(c.values[0]))
    w, v = (np.asarray(a, np.float64) for a in _knots(c))
    return _srgb_of(w, v, role == "reflectance")


def _srgb_of(w, v, reflectance: bool) -> np.ndarray:
    cmf5, d65 = _mi_tables()
    x = 360.0 + np.arange(1000) / 999.0 * 470.0
    inside = (x >= w[0]) & (x <= w[-1])
    i = np.clip(np.searchsorted(w, x, side="right") - 1, 0, len(w) - 2)
    x0, x1, y0, y1 = w[i], w[i + 1], v[i], v[i + 1]
    y = np.where(inside, (x * y0 - x1 * y0 - x * y1 + x0 * y1) / (x0 - x1), 0.0)
    t = (x - 360.0) * (94 / 470.0)
    j = np.clip(t.astype(int), 0, 93)
    f = t - j
    if reflectance:
        y = y * ((1 - f) * d65[j] + f * d65[j + 1]) * MI_CIE_D65_NORMALIZATION
    xyz = (((1 - f)[:, None] * cmf5[j] + f[:, None] * cmf5[j + 1]) * y[:, None]).sum(0)
    rgb = MI_XYZ_TO_SRGB @ (xyz * (470.0 / 1000.0) * MI_CIE_Y_NORMALIZATION)
    return np.clip(rgb, 0.0, 1.0) if reflectance else np.maximum(rgb, 0.0)


def _bsdf(m, name: str, spectral: bool) -> dict:
    """Mitsuba's BSDF for our material. Ours are two-sided (they reflect on the side the ray arrives from);
    Mitsuba's reflect on the front only, so the reflectors are wrapped in `twosided`."""
    P = m.params
    if m.type == "lambert":
        return {"type": "twosided", "bsdf": {"type": "diffuse",
                                             "reflectance": _colour(m.albedo, spectral, f"material {name!r}")}}
    if m.type in ("mirror", "conductor"):
        b = {"type": "conductor" if m.type == "mirror" else "roughconductor",
             "eta": {"type": "uniform" if spectral else "rgb", "value": float(P.get("eta", 1.5)) if spectral
                     else [float(P.get("eta", 1.5))] * 3},
             "k": {"type": "uniform" if spectral else "rgb", "value": float(P.get("k", 0.0)) if spectral
                   else [float(P.get("k", 0.0))] * 3},
             "specular_reflectance": _colour(m.albedo, spectral, f"material {name!r}")}
        if m.type == "conductor":
            b.update({"distribution": "beckmann" if int(P.get("distribution", 0)) == 1 else "ggx",
                      "alpha": float(P.get("alpha", 0.3)), "sample_visible": True})
        return {"type": "twosided", "bsdf": b}
    if m.type == "dielectric":
        if any(float(x) != 1.0 for x in m.albedo):
            raise NotTranslatable(f"material {name!r}: a tinted dielectric (Mitsuba's tints are per lobe)")
        return {"type": "dielectric", "int_ior": float(P.get("eta", 1.5)), "ext_ior": 1.0}
    if m.type == "rough_dielectric":
        eta = float(P.get("eta", 1.5))
        if eta == 1.0:
            raise NotTranslatable(f"material {name!r}: rough_dielectric at eta = 1 (the pass-through): Mitsuba's "
                                  "roughdielectric refuses int_ior = ext_ior")
        b = {"type": "roughdielectric", "distribution": "ggx", "alpha": float(P.get("alpha", 0.3)),
             "int_ior": eta, "ext_ior": 1.0, "sample_visible": True}
        if any(float(x) != 1.0 for x in m.albedo):   # our tint multiplies both lobes: Mitsuba's two tints
            tint = _colour(m.albedo, spectral, f"material {name!r}")
            b.update(specular_reflectance=tint, specular_transmittance=dict(tint))
        return b
    raise NotTranslatable(f"material {name!r}: BSDF {m.type} has no Mitsuba 3 plugin (Mitsuba 3 has no "
                          f"{'Oren-Nayar' if m.type == 'oren_nayar' else m.type} model)")


def has_spectra(scene: Scene) -> bool:
    """Does any material, emitter or light of the scene carry a spectrum?"""
    from reference_renderer.spectra import Spectrum

    vals = [m.albedo for m in scene.materials.values()]
    vals += [sh.emission.radiance for sh in scene.shapes if sh.emission is not None]
    vals += [p.intensity for p in scene.point_lights]
    vals += [scene.environment.radiance] if scene.environment is not None else []
    return any(isinstance(v, Spectrum) for v in vals)


def _sphere(sh, i: int, bsdf: dict, bsdfs: dict, ctx: dict):
    """A sphere: its centre and radius, or a to_world frame about its cap axis where it has a cap (material or
    emission). Each _<kind> returns (shape, bsdf, the to_world of a two-sided emitter's back copy or None)."""
    e = {"type": "sphere", "flip_normals": sh.orientation == "inward"}
    caps = sh.cap_material is not None or (sh.emission is not None and sh.emission.profile == "cap")
    if caps:
        axes = [tuple(unit(sh.cap_axis)) for _ in [0] if sh.cap_material is not None]
        axes += [tuple(unit(sh.emission.axis)) for _ in [0] if sh.emission is not None
                 and sh.emission.profile == "cap"]
        # one local frame for both caps: their axes must be parallel (the integrating sphere's port is the
        # complement of its emitting wall)
        if len(axes) == 2 and abs(abs(float(np.dot(axes[0], axes[1]))) - 1.0) > 1e-12:
            raise NotTranslatable(f"shapes[{i}]: a cap material and a cap emission about different axes")
        m = _z_to(axes[0]) @ np.diag([sh.radius, sh.radius, sh.radius, 1.0])
        m[:3, 3] = sh.center
        e["to_world"] = _matrix(m)
        if sh.cap_material is not None:
            if bsdf["type"] != "twosided" or bsdf["bsdf"]["type"] != "diffuse" or \
                    bsdfs[sh.cap_material]["type"] != "twosided" or \
                    bsdfs[sh.cap_material]["bsdf"]["type"] != "diffuse":
                raise NotTranslatable(f"shapes[{i}]: a cap material that is not Lambert on a Lambert sphere")
            cap = bsdfs[sh.cap_material]["bsdf"]["reflectance"]
            bsdf = {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": _cap_texture(
                cap, bsdf["bsdf"]["reflectance"], sh.cap_cos)}}
    else:
        e.update({"center": list(sh.center), "radius": float(sh.radius)})
    return e, bsdf, None


def _disk(sh, i: int, bsdf: dict, bsdfs: dict, ctx: dict):
    """A disk: Mitsuba's unit disk in the xy plane carried onto it, and its back copy."""
    t1, t2 = tangent_frame(sh.normal)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = t1 * sh.radius, t2 * sh.radius, unit(sh.normal), sh.center
    e = {"type": "disk", "to_world": _matrix(m)}
    flip = m.copy()
    flip[:3, 1], flip[:3, 2] = -flip[:3, 1], -flip[:3, 2]
    flip[:3, 3] -= EMITTER_GAP * ctx["size"] * unit(sh.normal)
    return e, bsdf, flip


def _rectangle(sh, i: int, bsdf: dict, bsdfs: dict, ctx: dict):
    """A rectangle: Mitsuba's [-1, 1]² square carried onto the parallelogram, and its back copy."""
    u, v = np.asarray(sh.edge_u, float), np.asarray(sh.edge_v, float)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2] = u / 2, v / 2, unit(np.cross(u, v))
    m[:3, 3] = np.asarray(sh.corner, float) + (u + v) / 2
    e = {"type": "rectangle", "to_world": _matrix(m)}
    flip = m.copy()
    flip[:3, 1], flip[:3, 2] = -flip[:3, 1], -flip[:3, 2]
    flip[:3, 3] -= EMITTER_GAP * ctx["size"] * m[:3, 2]
    return e, bsdf, flip


def _mesh(sh, i: int, bsdf: dict, bsdfs: dict, ctx: dict):
    """A mesh: its triangles written as a PLY file (face normals); no back copy."""
    import trimesh

    tri = sh.triangles().reshape(-1, 3)
    faces = np.arange(len(tri)).reshape(-1, 3)
    tm = trimesh.Trimesh(vertices=tri, faces=faces, process=False)
    fname = f"{ctx['mesh_prefix']}_{i:03d}.ply"
    ctx["mesh_dir"].mkdir(parents=True, exist_ok=True)
    tm.export(str(ctx["mesh_dir"] / fname))
    e = {"type": "ply", "filename": str(ctx["mesh_dir"] / fname) if ctx["tmp"] else f"meshes/{fname}",
         "face_normals": True}
    return e, bsdf, None


# Each shape kind's translation (reference_renderer.shapes.KINDS names the kinds).
_SHAPES = {"sphere": _sphere, "disk": _disk, "rectangle": _rectangle, "mesh": _mesh}


def translate(scene: Scene, spp: int = 64, mesh_dir: str | os.PathLike | None = None,
              mesh_prefix: str = "mesh", variant: str = "scalar_rgb") -> dict:
    """The neutral description of `scene` for `variant` (raises NotTranslatable). Meshes are written as PLY into
    mesh_dir (a temporary directory when None) and referenced by path relative to it (absolute when temporary)."""
    spectral = "spectral" in variant
    if scene.film.mode == "rgb" and spectral:
        raise NotTranslatable("an RGB film: the spectral variant would not reduce the spectra to RGB first")
    if isinstance(scene.sensor, Camera) and scene.sensor.shutter[1] > scene.sensor.shutter[0]:
        raise NotTranslatable("motion blur: Mitsuba 3's shapes have no keyframed motion")
    for i, sh in enumerate(scene.shapes):
        if getattr(sh, "motion", None) is not None:
            raise NotTranslatable(f"shapes[{i}]: motion (Mitsuba 3's shapes have no keyframed motion)")
        if sh.emission is not None and sh.emission.modulation is not None:
            raise NotTranslatable(f"shapes[{i}]: time-varying emission L_e(t) (Mitsuba 3's emitters are constant)")
    d: dict = {"type": "scene"}
    it = scene.integrator
    nested = {"type": "path", "max_depth": it.max_depth + 1 if it.max_depth >= 0 else -1,
              # Mitsuba's path loop counts the vertices it has sampled a BSDF direction at and applies roulette once
              # that count reaches rr_depth, before tracing the new ray: our rr_start scattering events exactly
              "rr_depth": max(it.rr_start, 1) if it.rr == "throughput" else 1 << 30}
    d["integrator"] = {"type": "moment", "nested": nested}
    sampler = {"type": "independent", "sample_count": int(spp)}
    # a spectral variant records CIE XYZ (its sRGB of a grey scene's constant spectrum is illuminant E's, not
    # grey): the grey cases are judged on Y, which is the grey value; the spectral ones on X, Y and Z
    # fmt = "xyz" if spectral else "rgb"; an RGB variant records XYZ too where the scene has spectra (reduced to
    # sRGB, `rgb_mode_reduction`): their sRGB channels differ, and the moments Mitsuba gives are per XYZ channel,
    # so each channel's variance is its own; they are judged on X, Y, Z as the spectral cases are
    fmt = "xyz" if spectral or has_spectra(scene) else "rgb"
    size = scene_size(scene)
    if isinstance(scene.sensor, Probe):
        one = {"type": "hdrfilm", "width": 1, "height": 1, "pixel_format": fmt, "rfilter": {"type": "box"}}
        for j, r in enumerate(scene.sensor.rays):
            d[f"sensor_{j:03d}"] = {"type": "radiancemeter", "id": f"sensor_{j:03d}", "origin": list(r.origin),
                                    "direction": list(unit(r.direction)), "film": dict(one), "sampler": dict(sampler)}
        if scene.sensor.irradiance and scene.point_lights:
            raise NotTranslatable("irradiance probes lit by a point light: Mitsuba's irradiancemeter starts paths at "
                                  "the probe and the path integrator makes no light connection at the sensor, so a "
                                  "delta light's direct term is never collected (measured: closed_box -51 %)")
        for j, q in enumerate(scene.sensor.irradiance, len(scene.sensor.rays)):
            t1, t2 = tangent_frame(q.normal)
            r = PROBE_RADIUS * size
            m = np.eye(4)
            m[:3, 0], m[:3, 1], m[:3, 2] = t1 * r, t2 * r, unit(q.normal)
            m[:3, 3] = np.asarray(q.point, float) + r * unit(q.normal)
            d[f"probe_{j:03d}"] = {"type": "disk", "to_world": _matrix(m), "bsdf": {"type": "null"},
                                   "sensor": {"type": "irradiancemeter", "id": f"irradiance_{j:03d}", "film": dict(one),
                                              "sampler": dict(sampler)}}
    else:
        c: Camera = scene.sensor
        film = {"type": "hdrfilm", "width": c.width, "height": c.height, "pixel_format": fmt,
                "rfilter": {"type": "box"}}
        frame = look_at(c.position, c.look_at, c.up)
        if c.type == "perspective":
            d["sensor"] = {"type": "perspective", "fov": float(c.fov), "fov_axis": "y", "to_world": _matrix(frame),
                           "film": film, "sampler": sampler}
        else:
            if c.width != c.height:
                raise NotTranslatable("orthographic camera with a non-square film")
            s = np.diag([c.view_width / 2, c.view_width / 2, 1.0, 1.0])
            d["sensor"] = {"type": "orthographic", "to_world": _matrix(frame @ s), "film": film, "sampler": sampler}
    bsdfs = {name: _bsdf(m, name, spectral) for name, m in scene.materials.items()}
    tmp = mesh_dir is None
    if tmp:
        mesh_dir = tempfile.mkdtemp(prefix="fredholm-mitsuba-")
    mesh_dir = Path(mesh_dir)
    ctx = {"size": size, "mesh_dir": mesh_dir, "tmp": tmp, "mesh_prefix": mesh_prefix}
    for i, sh in enumerate(scene.shapes):
        key = f"shape_{i:03d}"
        shape_of = _SHAPES.get(sh.kind)
        if shape_of is None:
            raise NotTranslatable(f"shapes[{i}]: no Mitsuba translation of a {sh.kind}")
        # flip: the to_world of the back copy of a two-sided emitter, or None
        e, bsdf, flip = shape_of(sh, i, bsdfs[sh.material], bsdfs, ctx)
        e["bsdf"] = bsdf
        if sh.emission is not None:
            em = sh.emission
            le = _colour(em.radiance, spectral, f"shapes[{i}].emission.radiance", "emission")
            if em.profile == "cap":
                # a checkerboard's colours are reflectances ([0, 1]) when given as RGB: a grey radiance goes in as
                # a uniform spectrum, which takes any value
                off = {"type": "uniform", "value": 0.0}
                if le.get("type") == "srgb_of":
                    raise NotTranslatable(f"shapes[{i}]: a spectral cap emission in an RGB variant (Mitsuba's "
                                          "checkerboard clamps RGB to [0, 1])")
                if le.get("type") == "rgb":
                    if len(set(le["value"])) > 1:
                        raise NotTranslatable(f"shapes[{i}]: a coloured cap emission (Mitsuba's checkerboard clamps "
                                              "RGB to [0, 1])")
                    le = {"type": "uniform", "value": le["value"][0]}
                # the cap about the emission axis: in the local frame set above its axis is ±z
                axis = unit(em.axis)
                local_z = np.asarray(e["to_world"]["matrix"])[:3, 2]
                c = em.cos_theta if float(np.dot(axis, local_z)) > 0 else -em.cos_theta
                le = _cap_texture(le, off, c) if float(np.dot(axis, local_z)) > 0 else _cap_texture(off, le, c)
            elif em.profile != "uniform":
                raise NotTranslatable(f"shapes[{i}]: the {em.profile} emission profile has no Mitsuba equivalent")
            e["emitter"] = {"type": "area", "radiance": le}
            if em.two_sided:
                if flip is None:
                    raise NotTranslatable(f"shapes[{i}]: two-sided emission on a {type(sh).__name__.lower()} "
                                          "(Mitsuba's area emitter is one-sided; only disks and rectangles are "
                                          "doubled back to back)")
                d[key + "_back"] = dict(e, to_world=_matrix(flip))
        d[key] = e
    for i, p in enumerate(scene.point_lights):
        d[f"point_{i:03d}"] = {"type": "point", "position": list(p.position),
                               "intensity": _colour(p.intensity, spectral, f"point_lights[{i}].intensity",
                                                    "emission")}
    if scene.environment is not None:
        d["environment"] = {"type": "constant",
                            "radiance": _colour(scene.environment.radiance, spectral, "environment.radiance",
                                               "emission")}
    return d


def desc_format(desc: dict) -> str:
    """The film's pixel format of a neutral description (the camera's, or the first probe's)."""
    for k, v in desc.items():
        if isinstance(v, dict):
            f = v.get("film") or v.get("sensor", {}).get("film")
            if f:
                return f["pixel_format"]
    return "rgb"


def why_not(scene: Scene) -> str | None:
    """None when the scene translates, else the reason."""
    try:
        translate(scene, mesh_dir=tempfile.mkdtemp(prefix="fredholm-why-"))
    except (NotTranslatable, NotExportable) as exc:
        return str(exc)
    return None


# ---------------------------------------------------------------------------------------------------------------
# Expected values for Mitsuba's own model definitions
#
# Where Mitsuba's model is not ours the row is judged against Mitsuba's definition (include/mitsuba/render/
# microfacet.h and fresnel.h of Mitsuba 3.9, shipped in its wheel; https://mitsuba.readthedocs.io/en/stable/
# src/generated/plugins_bsdfs.html):
# - roughconductor: f = F(ω_i·m) D(m) G(ω_i, ω_o) / (4 cos θ_i cos θ_o) with Smith's *separable* masking-shadowing
#   G = G₁(ω_i) G₁(ω_o) (MicrofacetDistribution::G), where ours is height-correlated, G₂ = 1/(1 + Λ_i + Λ_o);
#   G₁ = 2/(1 + √(1 + α² tan²θ)) for GGX (the same as ours), and for Beckmann Mitsuba's rational approximation
#   G₁ = (3.535 a + 2.181 a²)/(1 + 2.276 a + 2.577 a²) for a = 1/(α tan θ) < 1.6, else 1 (Walter et al. 2007 eq. 27;
#   < 0.35 % from the exact Beckmann G₁ by Walter's bound). D is the same GGX or Beckmann as ours.
# - roughdielectric (src/bsdfs/roughdielectric.cpp, eval in radiance mode; wi the viewer): reflection
#   F D G/(4|cos θ_i| |cos θ_o|) and refraction with the factor η² of Walter's eq. 21 times the scale 1/η² that
#   it applies in radiance mode ("solid angle compression"), i.e. ours with the 1/e² radiance scaling, but with
#   the separable G = G₁(ω_i)G₁(ω_o); G₁ checks that each direction sees the facet from its own side; F is
#   fresnel.h's unpolarised dielectric reflectance (1 under total internal reflection); the default distribution
#   is Beckmann, so GGX is sent. Checked against Mitsuba 3.9.1's own eval in tests/test_mitsuba_translation.py.
# - conductor (our mirror): F is the exact unpolarised Fresnel reflectance of n + ik (fresnel_conductor, after
#   Moeller 1988): the same function as brdfs.microfacet.fresnel_conductor, so our closed forms hold.
# - dielectric: lossless, so a furnace stays at L_env whatever its Fresnel convention.

def _g1_mitsuba(dist: int, alpha: float, w) -> np.ndarray:
    from brdfs import microfacet as mf

    w = np.asarray(w, np.float64)
    if dist == mf.GGX:
        return mf.G1(dist, alpha, w)
    r = np.sqrt(w[..., 0] ** 2 + w[..., 1] ** 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.abs(w[..., 2]) / (alpha * r)
        g = np.where(a >= 1.6, 1.0, (3.535 * a + 2.181 * a * a) / (1 + 2.276 * a + 2.577 * a * a))
    return np.where(r == 0, 1.0, np.where(w[..., 2] > 0, g, 0.0))


def roughconductor_albedo(dist: int, alpha: float, mu: float, n: float, k: float, n_t: int = 64,
                          n_phi: int = 32) -> float:
    """E(μ) = ∫ f cos θ_i dω_i of Mitsuba's roughconductor (separable Smith G, Mitsuba's G₁), by the quadrature
    over microfacet normals of brdfs.microfacet.single_scatter_albedo (dω_i = 4 (ω_o·h) dω_h, pieces split at the
    support's edge and at the Fresnel kink): E = ∫ F D G₁(ω_i) G₁(ω_o) (ω_o·h)/cos θ_o dω_h. The separable G
    vanishes at the horizon like G₂, so the rule's error bound carries over; tests/test_mitsuba_translation.py
    checks it against the rule at twice the nodes."""
    from brdfs import microfacet as mf

    mu = float(mu)
    kink = float(np.sqrt(1 - n * n)) if k == 0 and 0 < n < 1 else None
    wo = np.array([np.sqrt(max(0.0, 1 - mu * mu)), 0.0, mu])
    cuts = (lambda phi: mf.cos_cuts(mu, phi, kink)) if kink is not None else None
    m, W = mf.normal_rule(alpha, mu, mf.reflect_top(mu), cuts, n_t, n_phi, mf.cos_events(mu, kink) if cuts else ())
    om = m @ wo
    wi = 2 * om[:, None] * m - wo
    ok = (om > 0) & (wi[:, 2] > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        g = np.where(ok, mf.fresnel_conductor(np.clip(om, 0, 1), n, k) * mf.D(dist, alpha, m)
                     * _g1_mitsuba(dist, alpha, np.where(ok[:, None], wi, wo)) * _g1_mitsuba(dist, alpha, wo)
                     * om / mu, 0.0)
    return float(np.sum(g * W))


def roughdielectric_albedo(alpha: float, eta: float, mu: float) -> float:
    """a(μ) = ∫ f(ω_i, ω_o)|cos θ_i| dω_i of Mitsuba's roughdielectric (GGX) in radiance transport, ω_o at cos θ_o
    = μ (μ < 0: from inside, index η): rough_dielectric's radiance-albedo quadrature over microfacet normals with
    its G₂ swapped for Mitsuba's separable G₁(ω_i)G₁(ω_o). The lobes are otherwise ours: reflection F D G/(4|cos θ_i|
    |cos θ_o|), refraction with the 1/e² radiance scaling (roughdielectric.cpp's eval: the factor η² of its
    refraction term times the scale 1/η² it applies in radiance mode), F the unpolarised dielectric Fresnel
    (fresnel.h: 1 under total internal reflection); G₁ vanishes at the horizon like G₂, so the rule's breakpoints
    and its error bound carry over (tests/test_quadrature.py checks both against an adaptive reference)."""
    from brdfs import microfacet as mf, rough_dielectric as rd

    g1 = lambda w: mf.G1(mf.GGX, alpha, w)   # noqa: E731 — GGX: 2/(1 + √(1 + α² tan²θ)), Mitsuba's smith_g1
    return float(np.ravel(rd.albedo(1.0, [alpha, eta], mu, masking=lambda w, v: g1(w) * g1(v)))[0])


REDUCED = ("Mitsuba RGB-mode reduction of the spectra (its <spectrum> rule in RGB variants, spectrum_list_to_srgb: "
           "reflectance D65-weighted and clamped to [0, 1], emission unweighted), then the case's closed form per sRGB "
           "channel, recorded and judged as XYZ through Mitsuba's sRGB-to-XYZ matrix")


def _reduces(case: str, params: dict | None, variant: str) -> bool:
    """Is this an RGB-variant row of a scene with spectra (judged against Mitsuba's RGB-mode reduction)?"""
    import analytic_cases

    if "spectral" in variant:
        return False
    mod = analytic_cases.get(case)
    return mod.expected_reduced is not None and has_spectra(mod.scene(**(params or {})))


def model_definition(case: str, params: dict | None = None, variant: str = "scalar_rgb") -> str:
    """Which definition a Mitsuba row is judged against."""
    import analytic_cases

    mod = analytic_cases.get(case)
    p = mod.params(**(params or {}))
    if _reduces(case, params, variant):
        return REDUCED
    if case == "bsdf_furnace" and p.get("bsdf") == "conductor":
        return ("Mitsuba roughconductor: separable Smith G = G1(wi) G1(wo)" +
                (" with Mitsuba's rational Beckmann G1" if int(p["distribution"]) == 1 else " (GGX G1)") +
                ", exact conductor Fresnel; E(mu) by float64 quadrature (fredholm.adapters.mitsuba)")
    if case == "bsdf_furnace" and p.get("bsdf") == "rough_dielectric":
        return ("Mitsuba roughdielectric (GGX, radiance mode): Walter's lobes with the 1/e^2 radiance scaling of the "
                "refracted one (= ours) but separable Smith G = G1(wi) G1(wo); a(+-mu) by float64 quadrature "
                "(fredholm.adapters.mitsuba)")
    if case == "mirror_sphere" or (case == "bsdf_furnace" and p.get("bsdf") == "mirror"):
        return "Mitsuba conductor: exact unpolarised Fresnel of n + ik (= ours); the case's closed form"
    return "the case's closed form (Mitsuba's model is ours here)"


def expected(case: str, params: dict | None = None, variant: str = "scalar_rgb") -> np.ndarray:
    """The expected image for Mitsuba's definitions (`model_definition`): the case's own where they agree."""
    import analytic_cases

    mod = analytic_cases.get(case)
    params = dict(params or {})
    if _reduces(case, params, variant):
        return mod.expected_reduced(rgb_mode_reduction, **params) @ MI_SRGB_TO_XYZ.T
    e = mod.expected(**params)
    if case == "bsdf_furnace":
        p = mod.params(**params)
        if p["bsdf"] == "conductor" and p["geometry"] == "sphere":
            r = np.sqrt(1 - mod.module.mus(p) ** 2)
            mu = np.sqrt(np.maximum(0.0, 1 - r ** 2 - 0.013 ** 2))   # the probes sit at y = 0.013
            a = np.array([roughconductor_albedo(int(p["distribution"]), p["alpha"], x, p["eta"], p["k"]) for x in mu])
            v = np.concatenate([a * p["albedo"] * p["L_env"], [p["L_env"], p["L_env"]]])
            e = np.repeat(v[None, :, None], 3, axis=2)
        if p["bsdf"] == "rough_dielectric" and p["geometry"] == "disk":   # the probes sit at exactly ±μ_j
            mu = mod.module.mus(p)
            a = [roughdielectric_albedo(p["alpha"], p["eta"], s * x) for s in (1.0, -1.0) for x in mu]
            e = np.repeat((np.array(a) * p["albedo"] * p["L_env"])[None, :, None], 3, axis=2)
    return e


# ---------------------------------------------------------------------------------------------------------------
# Mitsuba dictionary and XML


def to_mitsuba(desc: dict, base_dir: str | os.PathLike | None = None):
    """The Mitsuba scene dictionary (needs mitsuba with a variant set)."""
    import mitsuba as mi

    def conv(key, v):
        if isinstance(v, dict):
            if "matrix" in v and len(v) == 1:
                return mi.ScalarTransform4f(v["matrix"])
            if "matrix3" in v and len(v) == 1:
                return mi.ScalarTransform3f(v["matrix3"])
            if v.get("type") == "rgb":
                return {"type": "rgb", "value": v["value"]}
            if v.get("type") == "srgb_of":   # Mitsuba's own reduction, as its XML parser applies it in RGB mode
                refl = v["role"] == "reflectance"
                rgb = mi.spectrum_list_to_srgb([float(x) for x in v["wavelengths"]],
                                               [float(x) for x in v["values"]], refl, refl)
                return {"type": "rgb", "value": [float(x) for x in rgb]}
            return {k: conv(k, x) for k, x in v.items()}
        if key == "filename" and base_dir is not None and not os.path.isabs(v):
            return str(Path(base_dir) / v)
        return v

    return {k: conv(k, v) for k, v in desc.items()}


TAGS = {"perspective": "sensor", "orthographic": "sensor", "radiancemeter": "sensor", "irradiancemeter": "sensor",
        "hdrfilm": "film", "independent": "sampler", "box": "rfilter", "sphere": "shape", "disk": "shape",
        "rectangle": "shape", "ply": "shape", "diffuse": "bsdf", "twosided": "bsdf", "conductor": "bsdf",
        "roughconductor": "bsdf", "dielectric": "bsdf", "roughdielectric": "bsdf", "null": "bsdf", "area": "emitter", "point": "emitter",
        "constant": "emitter", "path": "integrator", "moment": "integrator", "checkerboard": "texture"}
# objects whose XML tag carries no name (a scene's children, a shape's one bsdf/emitter/sensor …)
_UNNAMED = ("bsdf", "emitter", "film", "sampler", "rfilter", "sensor")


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
            if isinstance(v, dict) and ("matrix" in v or "matrix3" in v):
                vals = " ".join(num(x) for row in v.get("matrix", v.get("matrix3")) for x in row)
                out.append(f'{indent}<transform name={q(k)}><matrix value="{vals}"/></transform>')
            elif isinstance(v, dict) and v.get("type") == "uniform":
                out.append(f'{indent}<spectrum name={q(k)} value="{num(v["value"])}"/>')
            elif isinstance(v, dict) and v.get("type") == "irregular":
                out.append(f'{indent}<spectrum name={q(k)} type="irregular">')
                out.append(f'{indent}    <string name="wavelengths" value={q(v["wavelengths"])}/>')
                out.append(f'{indent}    <string name="values" value={q(v["values"])}/>')
                out.append(f"{indent}</spectrum>")
            elif isinstance(v, dict) and v.get("type") == "srgb_of":   # Mitsuba's parser reduces it in RGB mode
                pairs = ", ".join(f"{num(w)}:{num(x)}" for w, x in zip(v["wavelengths"], v["values"]))
                out.append(f'{indent}<spectrum name={q(k)} value="{pairs}"/>')
            elif isinstance(v, dict) and v.get("type") == "rgb":
                out.append(f'{indent}<rgb name={q(k)} value="{", ".join(num(x) for x in v["value"])}"/>')
            elif isinstance(v, dict):
                tag = TAGS[v["type"]]
                unnamed = (tag in _UNNAMED and d.get("type") != "twosided") or k.startswith(
                    ("shape_", "point_", "sensor_", "probe_")) or k == "environment"
                name = "" if unnamed else f" name={q(k)}"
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

        return translate(analytic_cases.get(case).scene(**params), variant=self.variant)

    def expected(self, case: str, params: dict) -> np.ndarray:
        """The expected image for Mitsuba's model definitions (module function `expected`)."""
        return expected(case, params, self.variant)

    def model_definition(self, case: str, params: dict) -> str:
        return model_definition(case, params, self.variant)

    def prepare(self, request: Request) -> None:
        """The JIT variants compile their kernels on the first render of a scene: one untimed render first."""
        if self.variant.startswith("llvm") and request.count:
            self._render(request.case, dict(request.params), request.count, request.seed ^ 0x5BD1E995)

    def settle(self) -> None:
        settle()

    def render_request(self, request: Request) -> Rendered:
        if request.samples is not None and request.samples[0] != 0:
            raise NotImplementedError(f"{self.name} renders [0, spp) only (Mitsuba's sampler has no sample offset), "
                                      f"not the sample range {request.samples}")
        return self._render(request.case, dict(request.params), request.count, request.seed)

    def render(self, case: str, params: dict, spp: int, seed: int, precision: str = "f32", label: str | None = None,
               warmup: bool = False) -> Rendered:
        """The older call: `warmup` renders once untimed first (counted as build time)."""
        return self._render(case, params, spp, seed, warmup)

    def _render(self, case: str, params: dict, spp: int, seed: int, warmup: bool = False) -> Rendered:
        import analytic_cases

        ok, why = self.available()
        if not ok:
            raise NotTranslatable(why)
        import mitsuba as mi

        mi.set_variant(self.variant)
        scene = analytic_cases.get(case).scene(**params)
        t0 = time.perf_counter()
        desc = translate(scene, spp, variant=self.variant)
        # The radiance probes see a scene without the irradiance probes' disks (a radiance probe may aim at an
        # irradiance probe's point, as form_factors' does); each irradiance probe sees a scene with its own disk
        # only: Mitsuba 3.9's load_dict refuses a second shape whose irradiancemeter has the same properties
        # ("An endpoint can be only be attached to a single shape").
        probes = [k for k in desc if k.startswith("probe_")]
        base = {k: v for k, v in desc.items() if not k.startswith("probe_")}
        parts = [base] if not probes or any(k.startswith("sensor_") for k in desc) else []
        parts += [dict({k: v for k, v in base.items() if not k.startswith("sensor_")}, **{k: desc[k]})
                  for k in probes]
        jobs = []   # (scene, sensor index) in the order of the probes: radiance, then irradiance, by id
        for part in parts:
            ms = mi.load_dict(to_mitsuba(part))
            sensors = sorted(range(len(ms.sensors())), key=lambda i: ms.sensors()[i].id())
            jobs += [(ms, i) for i in sensors]
        build = time.perf_counter() - t0
        if warmup:  # JIT-compile the kernels once (llvm): counted as build time, like PoCL's first launch
            t0 = time.perf_counter()
            mi.render(jobs[0][0], seed=(seed + 0x9E3779B9) % 2 ** 32, spp=spp, sensor=jobs[0][1])
            build += time.perf_counter() - t0
        rgbs, m1s, m2s = [], [], []
        seconds = 0.0
        for j, (ms, si) in enumerate(jobs):
            t0 = time.perf_counter()
            # one seed per sensor: Mitsuba's independent sampler seeds from (seed, pixel), so probes rendered with
            # one seed would share their random numbers
            img = mi.render(ms, seed=(seed * 1000003 + j) % 2 ** 32, spp=spp, sensor=si)
            np.asarray(img)  # forces evaluation in the JIT variants
            seconds += time.perf_counter() - t0
            bm = dict(ms.sensors()[si].film().bitmap().split())
            rgbs.append(np.asarray(bm["<root>"], np.float64)[..., :3])
            m1s.append(np.asarray(bm["nested"], np.float64)[..., :3])
            m2s.append(np.asarray(bm["m2_nested"], np.float64)[..., :3])
        global _LAST_END
        _LAST_END = time.perf_counter()
        cat = (lambda xs: np.concatenate(xs, axis=1)) if len(jobs) > 1 else (lambda xs: xs[0])
        rgb, m1, m2 = cat(rgbs), cat(m1s), cat(m2s)
        n = float(spp)
        # the moments are of CIE XYZ: per channel for an XYZ film; an RGB film's grey scenes share Y's variance
        var = np.maximum(m2 - m1 * m1, 0.0) * n / max(n - 1, 1)
        if desc_format(desc) != "xyz":
            var = np.repeat(var[..., 1:2], 3, -1)
        shape = rgb.shape
        nan = np.isnan(rgb).astype(np.uint64)
        inf = np.isinf(rgb).astype(np.uint64)
        M2 = var * (n - 1)
        mom = Moments(np.full(shape, spp, np.uint64), rgb, M2, nan, inf)
        npix = shape[0] * shape[1]
        return Rendered(mom, seconds, build, {"renderer": "mitsuba", "variant": self.variant,
                                              "mitsuba_version": mitsuba_version(), "precision": "f32",
                                              "samples_per_second": npix * spp / seconds if seconds > 0 else None,
                                              "integrator": desc["integrator"]})
