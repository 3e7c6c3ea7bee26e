r"""A renderer-neutral description of a case's scene, for adapters whose renderer has no analytic primitives.

`export(scene)` turns a tracer Scene (reference_renderer.scene) into an `Export`: the sensor (a `View` camera:
origin, frame, vertical field of view or view width, film size and shutter; or the probes), every shape as a
triangle mesh (`Shape`: vertices and faces wound counter-clockwise seen from its front, the side its normal and
its one-sided emission face, with the analytic description beside it), the materials as (model, parameters)
(`MaterialSpec`), the emitters (area emission per shape, one- or two-sided; point lights; a constant
environment) and the integrator's depth and roulette. Nothing here imports a renderer; an adapter maps the
Export onto its own scene format and says what it cannot express (`why_not`, plus its own reasons).

Frames. `look_at` is the frame of a camera at `origin` looking at `target`: columns left = up × forward,
up' = forward × left, forward, origin (Mitsuba's convention, which fredholm/adapters/mitsuba.py uses as is).
The tracer's image x axis is right = forward × up = −left and its rows run from the top (+up') down
(reference_renderer/pack.py). `tangent_frame(n)` gives two unit tangents t1, t2 with t1 × t2 = n.

Meshing, and what it does to the closed forms. A sphere becomes an icosphere (trimesh's: an icosahedron
subdivided `subdivisions` times, every vertex on the sphere, flat triangles in between, so the mesh is the
convex polyhedron inscribed in the sphere), a disk an inscribed regular `segments`-gon fan, a rectangle two
triangles (exact), a mesh itself (exact). Whether the case's closed form survives is the case's own argument:

- interior furnaces (interior_sphere and its spectral variants, generalized_furnace): L = L_e/(1 − ρ) (or L₀)
  holds for *any* closed enclosure of uniform L_e and ρ (every point sees only the enclosure: E = πL whatever
  its shape), so the inscribed mesh changes nothing; the camera must still lie inside it (checked);
- a convex object in a furnace seen orthographically (convex_furnace): the pixel is L_env [1 − (1 − a) c]
  with c the covered fraction of the pixel. The argument (a convex solid cannot see itself) holds for the
  convex polyhedron too, but c is now the coverage of the polyhedron's projection, the convex hull of its
  projected vertices, which is *inside* the disk: `expected` computes c exactly for the mesh actually sent
  (mesh_furnace.polygon_coverage, as mesh_furnace does), never the sphere's;
- anything whose closed form depends on the sphere's curvature (a cap emitter or port, a mirror sphere, a point
  light inside a sphere, a probe's hit point on the sphere) has no closed form for the tessellation: `why_not`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from reference_renderer.scene import Camera, Probe, Scene

from .base import NotTranslatable

# icosphere subdivisions for a sphere: 4 gives 5120 triangles (20·4⁴), whose inscribed polyhedron's projected
# area is 0.3 % below the disk's (the coverage change `expected` accounts for)
SPHERE_SUBDIVISIONS = 4
# an inscribed regular polygon for a disk: 256 sides, 0.01 % less area than the disk
DISK_SEGMENTS = 256


class NotExportable(NotTranslatable):
    """The scene uses something the neutral description (or a tessellation's closed form) cannot carry: a
    NotTranslatable, so that a row is reported `not translatable` with the reason."""


def unit(v) -> np.ndarray:
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v)


def look_at(origin, target, up) -> np.ndarray:
    """The look-at frame as a 4×4 matrix: columns left = up × forward, up' = forward × left, forward, origin."""
    o = np.asarray(origin, np.float64)
    d = unit(np.asarray(target, np.float64) - o)
    left = np.cross(unit(up), d)
    if np.linalg.norm(left) < 1e-12:
        raise NotExportable("the camera's up vector is parallel to its view direction")
    left = unit(left)
    up2 = np.cross(d, left)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = left, up2, d, o
    return m


def tangent_frame(n) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents t1, t2 with t1 × t2 = n (Duff et al. 2017, "Building an orthonormal basis, revisited")."""
    n = unit(n)
    s = math.copysign(1.0, n[2])
    a = -1.0 / (s + n[2])
    b = n[0] * n[1] * a
    t1 = np.array([1.0 + s * n[0] * n[0] * a, s * b, -s * n[0]])
    t2 = np.array([b, s + n[1] * n[1] * a, -n[1]])
    return t1, t2


def _round_corners(sh) -> list:
    return [np.asarray(sh.center) - sh.radius, np.asarray(sh.center) + sh.radius]


def _rect_corners(sh) -> list:
    c = np.asarray(sh.corner)
    return [c, c + sh.edge_u, c + sh.edge_v, c + np.asarray(sh.edge_u) + sh.edge_v]


# points whose bounding box holds the shape, per shape kind (reference_renderer.shapes.KINDS)
_CORNERS = {"sphere": _round_corners, "disk": _round_corners, "rectangle": _rect_corners,
            "mesh": lambda sh: list(sh.triangles().reshape(-1, 3))}


def scene_size(scene: Scene) -> float:
    """The largest extent of the box holding the origin and every shape (a length scale for offsets)."""
    pts = [np.zeros(3)]
    for sh in scene.shapes:
        pts += _CORNERS[sh.kind](sh)
    pts = np.asarray(pts)
    return float(np.max(pts.max(0) - pts.min(0)))


def to_rgb(value, role: str = "reflectance") -> tuple[float, float, float]:
    """A grey, RGB or spectral value as linear sRGB: a spectrum by the tracer's own RGB-mode reduction
    (spectra.reflectance_to_rgb: M·XYZ(ρ·D65)/Y(D65); radiance_to_rgb: M·XYZ(L)), role "reflectance" or
    "emission"."""
    from reference_renderer import spectra

    if isinstance(value, spectra.Spectrum):
        f = spectra.reflectance_to_rgb if role == "reflectance" else spectra.radiance_to_rgb
        return tuple(float(x) for x in f(value))
    if isinstance(value, (int, float)):
        return (float(value),) * 3
    return tuple(float(x) for x in value)


def srgb_to_xyz() -> np.ndarray:
    """The inverse of the tracer's XYZ → linear sRGB matrix (spectra.xyz_to_srgb_matrix, colour-science's): an RGB
    renderer's image and its reduced closed form are judged in XYZ, the spectral cases' channels."""
    from reference_renderer import spectra

    return np.linalg.inv(spectra.xyz_to_srgb_matrix())


def reduce_rgb(value, role: str) -> np.ndarray:
    """The linear sRGB (Rec.709) that a spectrum, grey or RGB value is sent to an RGB renderer as (Cycles,
    LuxCore): the tracer's own RGB-mode reduction (to_rgb) with negative channels set to 0, the `reduce` of the
    cases' expected_reduced. A spectrum outside the sRGB gamut reduces to a negative channel (spectral_sphere's albedo:
    R = -0.228), which no RGB renderer's reflectance can be; Cycles itself treats a negative colour as 0
    (measured: the interior sphere with that albedo sent as is rendered L_e,R, the ρ_R = 0 answer)."""
    return np.maximum(np.asarray(to_rgb(value, role), np.float64), 0.0)


REDUCED = ("the spectra sent as linear Rec.709 by the tracer's RGB-mode reduction (spectra.reflectance_to_rgb: "
           "M XYZ(rho D65)/Y(D65); radiance_to_rgb: M XYZ(L)), negative channels set to 0, then the case's closed "
           "form per channel (expected_reduced)")


def same_coverage(case: str, params: dict, ex: Export) -> None:
    """A spectral convex furnace (colorchecker_furnace) is judged with the case's own coverage c of each pixel:
    only where the icosphere's projection covers every pixel exactly as the disk does (a view inside both
    silhouettes: c = 1 everywhere, to the clipping's rounding)."""
    from analytic_cases import convex_furnace

    if case != "colorchecker_furnace":
        raise NotTranslatable(f"{case}: a spectral scene whose closed form is of the analytic shapes")
    (sh,) = ex.shapes
    mesh = projected_coverage(sh, ex.sensor)
    disk = convex_furnace.coverage(ex.sensor.width, ex.sensor.view_width, 1.0)
    if np.max(np.abs(mesh - disk)) > 1e-12:   # the clipping's rounding (1e-15) is no difference
        raise NotTranslatable(f"{case}: the view reaches the silhouette, where the icosphere's coverage is not "
                              "the sphere's (the reduced closed form takes the sphere's)")


@dataclass
class View:
    """A camera. `frame` is look_at's (columns left, up', forward, origin); `right` = −left is the image's +x.
    Perspective: `fov_y` (degrees, over the film's height); orthographic: `view_width` (scene units over the
    film's width; the height is view_width · height/width). Each pixel is the box-filtered mean over its square."""

    kind: str
    frame: np.ndarray
    width: int
    height: int
    fov_y: float | None = None
    view_width: float | None = None
    shutter: tuple[float, float] = (0.0, 0.0)

    @property
    def origin(self) -> np.ndarray:
        return self.frame[:3, 3]

    @property
    def forward(self) -> np.ndarray:
        return self.frame[:3, 2]

    @property
    def up(self) -> np.ndarray:
        return self.frame[:3, 1]

    @property
    def right(self) -> np.ndarray:
        return -self.frame[:3, 0]


@dataclass
class Probes:
    """Radiance probes (origin, direction: L(origin, −direction)) and irradiance probes (point, normal)."""

    rays: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    irradiance: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)


@dataclass
class Emitter:
    """Uniform area emission of `radiance` on the front of a shape (both sides when two_sided)."""

    radiance: object
    two_sided: bool = False


@dataclass
class Shape:
    """A shape as a triangle mesh: `vertices` (V, 3) float64, `faces` (F, 3) counter-clockwise seen from the
    front (the face normal (v1 − v0) × (v2 − v0) points to the front). `kind` and `analytic` are the original
    shape (sphere: center, radius, orientation; disk: center, normal, radius; rectangle: corner, edge_u,
    edge_v); `exact` is False where the mesh only approximates it (a sphere's icosphere, a disk's polygon)."""

    kind: str
    vertices: np.ndarray
    faces: np.ndarray
    material: str
    emission: Emitter | None
    analytic: dict
    exact: bool
    motion: object = None   # reference_renderer.motion.Motion (export with motion=True), else None

    @property
    def triangles(self) -> np.ndarray:
        return self.vertices[self.faces]

    @property
    def face_normals(self) -> np.ndarray:
        t = self.triangles
        n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        return n / np.linalg.norm(n, axis=1, keepdims=True)


@dataclass
class MaterialSpec:
    """The tracer's material: `model` (brdfs' name: lambert, oren_nayar, mirror, conductor, dielectric, …),
    `albedo` (grey, RGB or a spectrum) and its other `params` (eta, k, alpha, distribution, sigma …)."""

    model: str
    albedo: object
    params: dict


@dataclass
class Export:
    sensor: View | Probes
    shapes: list[Shape]
    materials: dict[str, MaterialSpec]
    point_lights: list[tuple[np.ndarray, object]]   # (position, intensity)
    environment: object | None                      # constant environment radiance, or None
    max_depth: int                                  # scattering events, −1 unbounded
    rr: str                                         # "off" | "throughput"
    rr_start: int
    nee: bool
    film_mode: str
    size: float                                     # scene_size: a length scale


def icosphere(center, radius: float, inward: bool, subdivisions: int = SPHERE_SUBDIVISIONS):
    """trimesh's icosphere (outward, counter-clockwise from outside), reversed for an inward sphere."""
    import trimesh

    ico = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    v = np.asarray(ico.vertices, np.float64)
    v = v / np.linalg.norm(v, axis=1, keepdims=True) * radius + np.asarray(center, np.float64)
    f = np.asarray(ico.faces, np.int64)
    return v, (f[:, ::-1].copy() if inward else f)


def disk_polygon(center, normal, radius: float, segments: int = DISK_SEGMENTS):
    """The inscribed regular polygon as a fan about the centre, counter-clockwise seen from the normal's side."""
    t1, t2 = tangent_frame(normal)
    phi = 2 * np.pi * np.arange(segments) / segments
    ring = np.asarray(center, np.float64) + radius * (np.cos(phi)[:, None] * t1 + np.sin(phi)[:, None] * t2)
    v = np.vstack([np.asarray(center, np.float64)[None], ring])
    k = np.arange(segments)
    f = np.column_stack([np.zeros(segments, np.int64), 1 + k, 1 + (k + 1) % segments])
    return v, f


def _sphere_mesh(sh, em, subdivisions: int, segments: int) -> Shape:
    v, f = icosphere(sh.center, sh.radius, sh.orientation == "inward", subdivisions)
    return Shape("sphere", v, f, sh.material, em, {"center": np.asarray(sh.center, float), "radius": sh.radius,
                                                  "orientation": sh.orientation}, False)


def _disk_mesh(sh, em, subdivisions: int, segments: int) -> Shape:
    v, f = disk_polygon(sh.center, sh.normal, sh.radius, segments)
    return Shape("disk", v, f, sh.material, em, {"center": np.asarray(sh.center, float),
                                                "normal": unit(sh.normal), "radius": sh.radius}, False)


def _rectangle_mesh(sh, em, subdivisions: int, segments: int) -> Shape:
    c, u, w = (np.asarray(x, np.float64) for x in (sh.corner, sh.edge_u, sh.edge_v))
    v = np.array([c, c + u, c + u + w, c + w])
    return Shape("rectangle", v, np.array([[0, 1, 2], [0, 2, 3]]), sh.material, em,
                 {"corner": c, "edge_u": u, "edge_v": w}, True)


def _mesh_mesh(sh, em, subdivisions: int, segments: int) -> Shape:
    tri = sh.triangles().reshape(-1, 3)
    return Shape("mesh", tri, np.arange(len(tri)).reshape(-1, 3), sh.material, em, {}, True)


# each shape kind of reference_renderer.shapes.KINDS as triangles (exact for the flat kinds)
_MESHES = {"sphere": _sphere_mesh, "disk": _disk_mesh, "rectangle": _rectangle_mesh, "mesh": _mesh_mesh}


def _shape(sh, subdivisions: int, segments: int) -> Shape:
    em = None if sh.emission is None else Emitter(sh.emission.radiance, bool(sh.emission.two_sided))
    if sh.kind not in _MESHES:   # pragma: no cover - every registered kind has its entry (test_scene_export)
        raise NotExportable(f"shape kind {sh.kind!r} has no triangle form here")
    return _MESHES[sh.kind](sh, em, subdivisions, segments)


def why_not(scene: Scene, motion: bool = False) -> str | None:
    """Why the neutral description cannot carry `scene` (None when it can): what the tracer's model has beyond
    static triangle meshes with uniform emission. With `motion` (for a renderer with keyframed rigid motion and
    a shutter) a shape's motion and the camera's shutter are carried (Shape.motion, View.shutter)."""
    if not motion and isinstance(scene.sensor, Camera) and scene.sensor.shutter[1] > scene.sensor.shutter[0]:
        return "motion blur (a shutter interval): the neutral description has static shapes only"
    for i, sh in enumerate(scene.shapes):
        if not motion and getattr(sh, "motion", None) is not None:
            return f"shapes[{i}]: keyframed motion (the neutral description has static shapes only)"
        if sh.emission is not None and sh.emission.modulation is not None:
            return f"shapes[{i}]: time-varying emission L_e(t)"
        if sh.emission is not None and sh.emission.profile != "uniform":
            return (f"shapes[{i}]: a {sh.emission.profile} emission profile on a sphere: its closed form is of the "
                    "spherical cap, which a tessellation does not have")
        if sh.kind == "sphere" and sh.cap_material is not None:
            return f"shapes[{i}]: a cap material (a port) on a sphere: its closed form is of the spherical cap"
    return None


def export(scene: Scene, subdivisions: int = SPHERE_SUBDIVISIONS, segments: int = DISK_SEGMENTS,
           motion: bool = False) -> Export:
    """The neutral description of `scene` (raises NotExportable with `why_not`'s reason); `motion` carries the
    shapes' keyframed motion (Shape.motion: the tracer's reference_renderer.motion.Motion, applied to the
    shape's vertices as given) and the shutter, for renderers that have them."""
    why = why_not(scene, motion)
    if why:
        raise NotExportable(why)
    s = scene.sensor
    if isinstance(s, Camera):
        sensor = View(s.type, look_at(s.position, s.look_at, s.up), int(s.width), int(s.height),
                      fov_y=float(s.fov) if s.type == "perspective" else None,
                      view_width=float(s.view_width) if s.type == "orthographic" else None,
                      shutter=tuple(float(x) for x in s.shutter))
    else:
        assert isinstance(s, Probe)
        sensor = Probes([(np.asarray(r.origin, float), unit(r.direction)) for r in s.rays],
                        [(np.asarray(q.point, float), unit(q.normal)) for q in s.irradiance])
    it = scene.integrator
    shapes = [_shape(sh, subdivisions, segments) for sh in scene.shapes]
    for sh, orig in zip(shapes, scene.shapes):
        sh.motion = getattr(orig, "motion", None) if motion else None
    out = Export(sensor, shapes,
                 {k: MaterialSpec(m.type, m.albedo, dict(m.params)) for k, m in scene.materials.items()},
                 [(np.asarray(p.position, float), p.intensity) for p in scene.point_lights],
                 None if scene.environment is None else scene.environment.radiance,
                 int(it.max_depth), it.rr, int(it.rr_start), bool(it.nee), scene.film.mode, scene_size(scene))
    if isinstance(sensor, View):
        for i, sh in enumerate(out.shapes):
            if sh.kind == "sphere" and sh.analytic["orientation"] == "inward" and \
                    np.linalg.norm(sensor.origin - sh.analytic["center"]) < sh.analytic["radius"] and \
                    not inside_convex(sh, sensor.origin):
                raise NotExportable(f"shapes[{i}]: the camera inside the sphere lies outside its icosphere")
    return out


def inside_convex(sh: Shape, x) -> bool:
    """Is x strictly inside the convex mesh `sh` (every face plane has x on its inner side)?"""
    t = sh.triangles
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    inward = sh.analytic.get("orientation") == "inward"
    d = np.einsum("ij,ij->i", n, np.asarray(x, float) - t[:, 0])
    return bool(np.all(d > 0) if inward else np.all(d < 0))


# ---------------------------------------------------------------------------------------------------------------
# Expected values for the mesh sent

SHAPE_INDEPENDENT = {
    "interior_sphere": "interior furnace: L = L_e/(1 - rho) holds for any closed enclosure (the icosphere sent)",
    "generalized_furnace": "generalized furnace: L = L0 holds for any closed scene (icosphere and polygon sent)",
    "narrowband_sphere": "interior furnace: shape-independent closed form (the icosphere sent)",
    "spectral_sphere": "interior furnace: shape-independent closed form (the icosphere sent)",
}
CONVEX_ORTHO = {
    "convex_furnace": "convex furnace: L_env [1 - (1 - rho) c] with c the exact coverage of the icosphere's "
                      "projection (the convex hull of its projected vertices), not the disk's",
}


def mesh_note(case: str) -> str | None:
    """How the case's closed form carries over to the meshes sent (None: it does not, or no mesh changes it)."""
    return SHAPE_INDEPENDENT.get(case) or CONVEX_ORTHO.get(case)


def projected_coverage(sh: Shape, view: View) -> np.ndarray:
    """The exact covered fraction of each pixel by the orthographic projection of a convex mesh: the convex
    hull of its vertices projected on (right, up), clipped per pixel row (mesh_furnace.polygon_coverage)."""
    from analytic_cases import mesh_furnace

    if view.kind != "orthographic" or view.width != view.height:
        raise NotExportable("projected coverage needs a square orthographic view")
    rel = sh.vertices - view.origin
    pts = np.column_stack([rel @ view.right, rel @ view.up])
    return mesh_furnace.polygon_coverage(mesh_furnace.convex_hull(pts), view.width, view.view_width)


def expected(case: str, params: dict, ex: Export) -> np.ndarray:
    """The expected image for the meshes of `ex`: the case's closed form where meshing leaves it unchanged
    (SHAPE_INDEPENDENT, or every shape exact), the convex furnace with the mesh's own coverage; else
    NotExportable."""
    import analytic_cases

    mod = analytic_cases.get(case)
    if case in SHAPE_INDEPENDENT or all(sh.exact for sh in ex.shapes):
        return mod.expected(**params)
    if case == "convex_furnace":
        p = mod.params(**params)
        (sh,) = ex.shapes
        c = projected_coverage(sh, ex.sensor)
        a = 0.0 if p["max_depth"] == 0 else p["rho"]
        return np.repeat((p["L_env"] * (1 - (1 - a) * c))[:, :, None], 3, axis=2)
    kinds = sorted({sh.kind for sh in ex.shapes if not sh.exact})
    raise NotExportable(f"{case}: its closed form is of the analytic {' and '.join(kinds)}; none is derived for "
                        "the tessellation a mesh-only renderer needs")


# ---------------------------------------------------------------------------------------------------------------
# Radiance probes as tiny orthographic cameras (for renderers that render cameras only: Cycles, LuxCore)
#
# A radiance probe (origin o, direction d: it reads L(o, −d)) becomes an orthographic camera at o looking along
# d, PROBE_PIXELS × PROBE_PIXELS pixels over a square footprint of width w = PROBE_FOOTPRINT × the scene's size
# centred on the probe's ray. The probe's value is the mean of its P² pixels, i.e. the box mean of the radiance
# leaving along −d over the whole footprint (the pixels tile it). Its expected value is computed for the mesh
# actually sent (`probe_view`): in a scene of one convex mesh in a furnace the front-facing faces' projections
# along d tile the silhouette without overlap, and on a flat face the leaving radiance is the same at every point
# (one normal, one view direction: a(μ_f) L_env), so
#     E[probe] = Σ_f c_f a(μ_f) L_env + (1 − Σ_f c_f) L_env,
# with c_f the exact fraction of the square covered by face f's projection (Sutherland–Hodgman clipping in
# float64). A footprint inside one facet gives its a(μ_f) L_env; one on an edge (bsdf_furnace's probe at μ = 1
# lies on an edge of the icosahedron) or across the silhouette (its grazing probe) the exact mix. Each pixel's
# expectation is the box mean over its part, so their mean is unbiased for this value whatever the sampler does
# within a pixel. The variance comes from replicas (the spread of the probe's pixel mean between independent
# renders), whatever the correlation between pixels within one render.
PROBE_PIXELS = 2
PROBE_FOOTPRINT = 1e-3
# cases whose expected value for the tessellated probes is derived here (`probe_expected`)
PROBE_CASES = {"bsdf_furnace": "convex furnace of one BSDF: a(mu) L_env at the mu of each facet under the probe's "
                               "footprint, weighted by its exact covered fraction (L_env beside the mesh)"}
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


def probe_view(ex: Export, o: np.ndarray, d: np.ndarray, index: int, shift_up: float = 0.0,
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


def probe_views(ex: Export, renderer: str, shift_up: float = 0.0, ups=None) -> list[ProbeView]:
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


def shift_proof_ups(ex: Export, renderer: str, shift: float) -> list[np.ndarray]:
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


def probe_expected(case: str, ex: Export, albedo, renderer: str, shift_up: float = 0.0, ups=None) -> np.ndarray:
    """The expected probe values (1, N, 3) for the tessellation sent and the certified footprints (PROBE_CASES):
    `albedo(material_name, μ)` is the renderer's own directional albedo of the mesh's material (per channel)."""
    if case not in PROBE_CASES:
        raise NotTranslatable(f"{case}: its probes' closed form is of the analytic shapes; none is derived here "
                              "for the tessellation sent")
    if ex.environment is None or ex.point_lights or any(sh.emission is not None for sh in ex.shapes):
        raise NotTranslatable(f"{case}: the furnace argument needs a constant environment as the only light")
    env = reduce_rgb(ex.environment, "emission")
    (sh,) = ex.shapes
    out = []
    for view in probe_views(ex, renderer, shift_up, ups):
        covered = view.covered
        # a footprint inside the silhouette: the clipped areas sum to 1 up to rounding (1e-15), normalised
        full = abs(covered - 1.0) < 1e-12
        mix = sum(c * np.asarray(albedo(sh.material, mu), np.float64) for _, c, mu in view.faces)
        out.append(env * (mix / covered if full else (1.0 - covered) + mix))
    return np.asarray(out, np.float64)[None]
