r"""Radiance probes as tiny orthographic cameras (for renderers that render cameras only: Cycles, LuxCore).

A radiance probe (origin o, direction d: it reads L(o, −d)) becomes an orthographic camera at o looking along
d, PROBE_PIXELS × PROBE_PIXELS pixels over a square footprint of width w = PROBE_FOOTPRINT × the scene's size
centred on the probe's ray. The probe's value is the mean of its P² pixels, i.e. the box mean of the radiance
leaving along −d over the whole footprint (the pixels tile it). Its expected value is computed for the mesh
actually sent (`probe_view`): for one convex mesh seen from outside, the faces the probe sees and the exact
fraction c_f of the square each covers (Sutherland–Hodgman clipping in float64), from which the case's
``expected_probe_cameras`` gives the probe's value (bsdf_furnace's: Σ_f c_f a(μ_f) L_env + (1 − Σ_f c_f) L_env,
a footprint inside one facet its a(μ_f) L_env, one on an edge or across the silhouette the exact mix). Each
pixel's expectation is the box mean over its part, so their mean is unbiased for this value whatever the sampler
does within a pixel. The variance comes from replicas (the spread of the probe's pixel mean between independent
renders), whatever the correlation between pixels within one render.

`probe_expected` applies the case's hook (analytic_cases/case.py) to the certified footprints; `camera_seeds`
is the seed of each probe camera of one render.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import analytic_cases

from ..gate.checks import check_seed
from .base import NotTranslatable
from .colour_reduction import reduce_rgb
from .tessellate import tangent_frame, unit

PROBE_PIXELS = 2
PROBE_FOOTPRINT = 1e-3
CONVEX_KINDS = ("sphere", "disk", "rectangle")


def clip_square(poly: np.ndarray, h: float, cy: float = 0.0) -> np.ndarray:
    """A convex polygon (k, 2) clipped to the square |x| ≤ h, |y − cy| ≤ h (Sutherland–Hodgman)."""
    for axis, sign in ((0, 1), (0, -1), (1, 1), (1, -1)):
        if len(poly) == 0:
            break
        c = cy if axis == 1 else 0.0
        inside = sign * (poly[:, axis] - c) <= h
        out = []
        for i in range(len(poly)):
            a, b = poly[i], poly[(i + 1) % len(poly)]
            ia, ib = inside[i], inside[(i + 1) % len(poly)]
            if ia:
                out.append(a)
            if ia != ib:
                t = (c + sign * h - a[axis]) / (b[axis] - a[axis])
                out.append(a + t * (b - a))
        poly = np.asarray(out).reshape(-1, 2)
    return poly


def polygon_area(p: np.ndarray) -> float:
    if len(p) < 3:
        return 0.0
    x, y = p[:, 0], p[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


@dataclass
class ProbeView:
    """One radiance probe's camera: `origin`, `forward` (the probe's direction), `right` and `up` (up × right =
    forward, the frame of tangent_frame(forward)), the footprint's width, and the faces under the footprint as
    [(face, covered fraction, μ)] (μ = cos θ_o of the face towards the probe)."""

    origin: np.ndarray
    forward: np.ndarray
    right: np.ndarray
    up: np.ndarray
    width: float
    faces: list

    @property
    def covered(self) -> float:
        return sum(c for _, c, _ in self.faces)


def probe_view(ex, o: np.ndarray, d: np.ndarray, index: int, shift_up: float = 0.0,
               up=None) -> ProbeView:
    """The camera of one radiance probe and the faces under its footprint; `shift_up` moves the square along
    `up` by that many footprint widths (what a renderer that offsets its image renders instead); `up` (⟂ d) rolls
    the camera about its ray (default: tangent_frame's)."""
    d = unit(d)
    if up is None:
        up, right = tangent_frame(d)   # up × right = d
    else:
        up = unit(np.asarray(up, np.float64) - (np.asarray(up, np.float64) @ d) * d)
        right = np.cross(d, up)        # up × (d × up) = d
    w = PROBE_FOOTPRINT * ex.size
    h = 0.5 * w
    if len(ex.shapes) != 1 or ex.shapes[0].kind not in CONVEX_KINDS or \
            (ex.shapes[0].kind == "sphere" and ex.shapes[0].analytic["orientation"] == "inward"):
        raise NotTranslatable("probes: the footprint's expected value is derived for one convex mesh seen from "
                              "outside (no occlusion between its faces)")
    sh = ex.shapes[0]
    n = sh.face_normals
    mu = -(n @ d)
    rel = sh.triangles - o
    if np.any(np.einsum("fvj,j->fv", rel, d) <= 0):
        raise NotTranslatable(f"probe {index}: the probe's origin is not in front of the whole mesh")
    p = np.stack([rel @ right, rel @ up], axis=-1)                        # (F, 3, 2)
    cy = shift_up * w
    # the faces the probe sees: the front faces (a disk is seen from either side: all its faces)
    facing = np.abs(mu) > 0 if sh.kind != "sphere" else mu > 0
    near = facing & (p[..., 0].min(1) < h) & (p[..., 0].max(1) > -h) & (p[..., 1].min(1) < cy + h) & \
        (p[..., 1].max(1) > cy - h)
    faces = []
    for f in np.flatnonzero(near):
        c = polygon_area(clip_square(p[f], h, cy)) / (w * w)
        if c > 0:
            faces.append((int(f), float(c), float(mu[f])))
    if sum(c for _, c, _ in faces) > 1 + 1e-9:
        raise AssertionError(f"probe {index}: faces overlap in projection")   # pragma: no cover - convex meshes
    return ProbeView(np.asarray(o, np.float64), d, right, up, w, faces)


def probe_views(ex, renderer: str, shift_up: float = 0.0, ups=None) -> list[ProbeView]:
    """One certified probe camera per radiance probe (irradiance probes are not translated); `ups`: each
    probe's camera up (None: tangent_frame's)."""
    if ex.sensor.irradiance:
        raise NotTranslatable(f"irradiance probes: {renderer} has no cosine-weighted point sensor (its cameras "
                              "read radiance)")
    if not ex.sensor.rays:
        raise NotTranslatable("a probe sensor without radiance probes")
    ups = ups or [None] * len(ex.sensor.rays)
    return [probe_view(ex, np.asarray(o, np.float64), np.asarray(d, np.float64), i, shift_up, u)
            for i, ((o, d), u) in enumerate(zip(ex.sensor.rays, ups))]


def shift_proof_ups(ex, renderer: str, shift: float) -> list[np.ndarray]:
    """For a renderer whose image is offset along its up axis by `shift` footprint widths (LuxCore: one pixel
    row, fredholm/adapters/luxcore.py), a camera roll per probe under which the offset square sees the same
    faces with the same covered fractions (to 1e-12) as the nominal one, for both signs of the offset: the
    default frame where the footprint is uniform (inside one facet, or beside the mesh), else an `up` along an
    edge of a face under the footprint (a footprint cut by one straight edge, a facet edge or the silhouette,
    covers the same fractions when moved along that edge; faces of one μ count as one). NotTranslatable where
    no roll does (a vertex under the footprint)."""
    def mix(v: ProbeView) -> list:
        # the expected value sees a face only through its μ (one shape, one material): faces of equal μ (a flat
        # mesh's, the disk's fan) are pooled, so a footprint on many coplanar faces counts as uniform
        by_mu: dict = {}
        for _, c, mu in v.faces:
            by_mu[round(mu, 12)] = by_mu.get(round(mu, 12), 0.0) + c
        return sorted(by_mu.items())

    def same(a: ProbeView, b: ProbeView) -> bool:
        fa, fb = mix(a), mix(b)
        return len(fa) == len(fb) and all(x == y and abs(c - e) < 1e-12 for (x, c), (y, e) in zip(fa, fb))

    out = []
    sh = ex.shapes[0] if len(ex.shapes) == 1 else None
    for i, (o, d) in enumerate(ex.sensor.rays):
        nominal = probe_view(ex, o, d, i)
        cands = [None] + ([] if sh is None else [sh.vertices[sh.faces[f][(k + 1) % 3]] - sh.vertices[sh.faces[f][k]]
                                                 for f, _, _ in nominal.faces for k in range(3)])
        for u in cands:
            if u is not None and np.linalg.norm(np.cross(u, d)) < 1e-9 * np.linalg.norm(u):
                continue
            v0 = probe_view(ex, o, d, i, 0.0, u)
            if all(same(v0, probe_view(ex, o, d, i, s, u)) for s in (shift, -shift)):
                out.append(v0.up)
                break
        else:
            raise NotTranslatable(f"probe {i}: no camera roll makes its footprint insensitive to {renderer}'s "
                                  f"offset of {shift} footprint widths (a vertex under the footprint)")
    return out


def probe_expected(case: str, ex, albedo, renderer: str, shift_up: float = 0.0, ups=None) -> np.ndarray:
    """The expected probe values (1, N, 3) for the tessellation sent and the certified footprints, by the case's
    ``expected_probe_cameras`` hook: `albedo(material_name, μ)` is the renderer's own directional albedo of the
    mesh's material (per channel)."""
    hook = analytic_cases.get(case).expected_probe_cameras
    if hook is None:
        raise NotTranslatable(f"{case}: its probes' closed form is of the analytic shapes; none is derived here "
                              "for the tessellation sent")
    if ex.environment is None or ex.point_lights or any(sh.emission is not None for sh in ex.shapes):
        raise NotTranslatable(f"{case}: the furnace argument needs a constant environment as the only light")
    env = reduce_rgb(ex.environment, "emission")
    (sh,) = ex.shapes
    return hook(probe_views(ex, renderer, shift_up, ups), lambda mu: albedo(sh.material, mu), env)


def camera_seeds(seed: int, cameras: int) -> list[int]:
    """The seed of each probe camera of one render of seed `seed`: camera 0 the render's own, camera j > 0
    ``check_seed(seed, "probe camera", j)`` (fredholm.gate.checks, the 32-bit seed rule of every check). The
    probe cameras are separate renders of a few pixels, and a renderer's random numbers are a function of the
    pixel, the sample and the seed: with one seed for all of them the probes would draw the same numbers,
    correlated, where the row's pooled test takes them as independent. An adapter maps each into its
    renderer's seed range."""
    return [int(seed)] + [check_seed(int(seed), "probe camera", j) for j in range(1, cameras)]
