"""The scene model: dataclasses, JSON loading and validation.

A scene is a sensor, a list of shapes (each with a material and an optional area emission), point lights, an
optional constant environment and the integrator settings. Everything is validated when the scene is built, so
the tracer never sees a NaN radiance, a negative albedo or a missing mesh: bad input raises `InputError` naming
the JSON field (for example ``shapes[0].emission.radiance``) and the fix.

Conventions (see docs/architecture.md): radiance in linear sRGB primaries; lengths in any unit (the tracer is scale
invariant); a sphere's ``orientation`` says which side its normal, and hence its emission, faces.
"""

from __future__ import annotations

import copy
import json
import os
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from . import fields, spectra
from .errors import InputError
from .motion import Modulation, Motion, modulation_from, motion_from, validate_modulation, validate_motion, \
    validate_shutter

Vec3 = tuple[float, float, float]

# Materials known to the tracer. Each name has brdfs/<name>.cl and brdfs/<name>.py.
BSDF_TYPES = ("lambert", "oren_nayar", "phong", "conductor", "dielectric", "mirror", "rough_dielectric",
              "compensated_conductor")


# --------------------------------------------------------------------------------------------------------------
# The model.


@dataclass
class Material:
    """A BSDF: ``type`` names a model of `brdfs/`, ``albedo`` its reflectance (RGB), ``params`` the rest."""

    type: str = "lambert"
    albedo: Vec3 = (0.5, 0.5, 0.5)
    params: dict[str, float] = field(default_factory=dict)


@dataclass
class Emission:
    """Area emission on a shape's front side (the side its normal faces), or both sides when ``two_sided``.

    ``profile`` ``uniform`` emits ``radiance`` everywhere; ``cap`` (spheres only) emits it where the unit vector
    from the centre to the point makes an angle θ with ``axis`` such that cos θ ≥ ``cos_theta`` (a spherical cap
    of area 2πR²(1 − cos_theta)), and nothing elsewhere.
    """

    radiance: Vec3 = (1.0, 1.0, 1.0)
    profile: str = "uniform"
    axis: Vec3 = (0.0, 0.0, 1.0)
    cos_theta: float = 0.0
    two_sided: bool = False
    modulation: Modulation | None = None  # L_e(t) = radiance · (1 + a sin(2π t/P + φ)), motion.py


@dataclass
class Sphere:
    center: Vec3 = (0.0, 0.0, 0.0)
    radius: float = 1.0
    orientation: str = "outward"  # "inward": the normal points to the centre (a camera inside sees the front)
    material: str = "default"
    emission: Emission | None = None
    # An optional second material on the cap where (x − centre)/R · cap_axis ≥ cap_cos (a port, a patch).
    cap_material: str | None = None
    cap_axis: Vec3 = (0.0, 0.0, 1.0)
    cap_cos: float = 1.0
    motion: Motion | None = None  # keyframed rigid motion, motion.py


@dataclass
class Disk:
    center: Vec3 = (0.0, 0.0, 0.0)
    normal: Vec3 = (0.0, 0.0, 1.0)
    radius: float = 1.0
    material: str = "default"
    emission: Emission | None = None
    motion: Motion | None = None


@dataclass
class Rectangle:
    """The parallelogram corner + a·edge_u + b·edge_v, a, b ∈ [0, 1]; its normal is edge_u × edge_v."""

    corner: Vec3 = (0.0, 0.0, 0.0)
    edge_u: Vec3 = (1.0, 0.0, 0.0)
    edge_v: Vec3 = (0.0, 1.0, 0.0)
    material: str = "default"
    emission: Emission | None = None
    motion: Motion | None = None


@dataclass
class Mesh:
    """A triangle mesh: from ``file`` (OBJ, PLY, … through trimesh) or given ``vertices`` and ``faces``.

    Face normals follow the winding (counter-clockwise seen from the front); ``flip_normals`` reverses them.
    ``scale`` and ``translate`` are applied to the vertices, in that order.
    """

    file: str | None = None
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None
    scale: float = 1.0
    translate: Vec3 = (0.0, 0.0, 0.0)
    flip_normals: bool = False
    material: str = "default"
    emission: Emission | None = None
    motion: Motion | None = None  # a BVH of its own in object space (pack.py, kernels/motion_mesh.cl)

    def triangles(self) -> np.ndarray:
        """(n, 3, 3) float64 corner positions after the transform and the optional flip."""
        v = np.asarray(self.vertices, dtype=np.float64) * self.scale + np.asarray(self.translate)
        f = np.asarray(self.faces, dtype=np.int64)
        if self.flip_normals:
            f = f[:, ::-1]
        return v[f]


@dataclass
class PointLight:
    """An isotropic point source of radiant intensity ``intensity`` (W/sr per channel)."""

    position: Vec3 = (0.0, 0.0, 0.0)
    intensity: Vec3 = (1.0, 1.0, 1.0)


@dataclass
class Environment:
    """A constant environment: every ray that leaves the scene sees ``radiance``."""

    radiance: Vec3 = (1.0, 1.0, 1.0)


@dataclass
class Camera:
    """A pinhole (``perspective``, vertical field of view ``fov`` in degrees) or ``orthographic`` camera
    (``view_width`` wide in scene units). Each pixel is the mean radiance over its square footprint (box filter).
    """

    type: str = "perspective"
    position: Vec3 = (0.0, 0.0, 0.0)
    look_at: Vec3 = (0.0, 0.0, -1.0)
    up: Vec3 = (0.0, 1.0, 0.0)
    fov: float = 90.0
    view_width: float = 2.0
    width: int = 64
    height: int = 64
    shutter: tuple[float, float] = (0.0, 0.0)  # [t0, t1]: each sample's time is uniform over it (motion.py)


@dataclass
class RadianceProbe:
    origin: Vec3
    direction: Vec3


@dataclass
class IrradianceProbe:
    point: Vec3
    normal: Vec3


@dataclass
class Probe:
    """A probe sensor: one output "pixel" per probe, radiance probes first, then irradiance probes.

    A radiance probe measures L(origin, −direction), the radiance arriving at ``origin`` from ``direction``.
    An irradiance probe measures E = ∫ L_i cos θ dω over the hemisphere of ``normal`` at ``point``; it is
    estimated as π times the outgoing radiance of a virtual white Lambertian surface at the point.
    """

    rays: list[RadianceProbe] = field(default_factory=list)
    irradiance: list[IrradianceProbe] = field(default_factory=list)

    @property
    def count(self) -> int:
        return len(self.rays) + len(self.irradiance)


@dataclass
class Integrator:
    """Unidirectional path tracing.

    ``max_depth`` counts scattering events (0 = only emission seen directly; −1 = unbounded, which needs Russian
    roulette). ``nee`` turns on next-event estimation with MIS (power heuristic) against BSDF sampling.
    ``rr`` is ``off`` or ``throughput``: from ``rr_start`` scattering events on, a path survives with probability
    min(1, max channel of its throughput) and is reweighted by its inverse (no upper cap on survival).
    """

    max_depth: int = -1
    nee: bool = False
    rr: str = "throughput"
    rr_start: int = 1


@dataclass
class Film:
    """What a pixel records. ``mode`` ``rgb``: linear sRGB radiance; ``spectral``: wavelengths are sampled
    (kernels/spectrum.cl) and the film records CIE XYZ and ``bins`` equal spectral bins over [360, 830] nm
    (kernels/film.cl); ``auto`` (the default) is spectral exactly when a material or emitter is a spectrum.
    In RGB mode a spectrum is reduced to linear sRGB (spectra.reflectance_to_rgb / radiance_to_rgb)."""

    mode: str = "auto"
    bins: int = 0


@dataclass
class Scene:
    sensor: Camera | Probe = field(default_factory=Camera)
    shapes: list[Sphere | Disk | Rectangle | Mesh] = field(default_factory=list)
    materials: dict[str, Material] = field(default_factory=lambda: {"default": Material()})
    point_lights: list[PointLight] = field(default_factory=list)
    environment: Environment | None = None
    integrator: Integrator = field(default_factory=Integrator)
    non_physical: bool = False
    name: str = "scene"
    film: Film = field(default_factory=Film)

    @property
    def spectral(self) -> bool:
        """Does this scene render spectrally (Film.mode)?"""
        if self.film.mode != "auto":
            return self.film.mode == "spectral"
        vals = [m.albedo for m in self.materials.values()]
        vals += [sh.emission.radiance for sh in self.shapes if sh.emission is not None]
        if self.environment is not None:
            vals.append(self.environment.radiance)
        return any(isinstance(v, spectra.Spectrum) for v in vals)

    # ---------------------------------------------------------------------------------------------------------
    @property
    def width(self) -> int:
        return self.sensor.count if isinstance(self.sensor, Probe) else self.sensor.width

    @property
    def height(self) -> int:
        return 1 if isinstance(self.sensor, Probe) else self.sensor.height

    def with_resolution(self, width: int | None, height: int | None) -> "Scene":
        if width is None and height is None:
            return self
        if isinstance(self.sensor, Probe):
            raise InputError("--width/--height", "a probe sensor has one output per probe",
                             "drop --width and --height for probe scenes")
        s = copy.copy(self)
        s.sensor = replace(self.sensor, width=width or self.sensor.width, height=height or self.sensor.height)
        s.validate()
        return s

    def scaled(self, s: float) -> "Scene":
        """The same scene with every length multiplied by ``s``. Radiance is scale invariant; a point light's
        intensity is multiplied by s² so that its irradiance I/d² is unchanged too: the image must not change."""
        out = copy.deepcopy(self)
        sv = lambda v: tuple(s * c for c in v)  # noqa: E731
        for sh in out.shapes:
            if isinstance(sh, Sphere):
                sh.center, sh.radius = sv(sh.center), sh.radius * s
            elif isinstance(sh, Disk):
                sh.center, sh.radius = sv(sh.center), sh.radius * s
            elif isinstance(sh, Rectangle):
                sh.corner, sh.edge_u, sh.edge_v = sv(sh.corner), sv(sh.edge_u), sv(sh.edge_v)
            elif isinstance(sh, Mesh):
                sh.scale, sh.translate = sh.scale * s, sv(sh.translate)
            if getattr(sh, "motion", None) is not None:
                sh.motion = sh.motion.scaled(s)
        for pl in out.point_lights:
            pl.position, pl.intensity = sv(pl.position), tuple(c * s * s for c in pl.intensity)
        if isinstance(out.sensor, Camera):
            out.sensor.position, out.sensor.look_at = sv(out.sensor.position), sv(out.sensor.look_at)
            out.sensor.view_width *= s
        else:
            for r in out.sensor.rays:
                r.origin = sv(r.origin)
            for p in out.sensor.irradiance:
                p.point = sv(p.point)
        out.validate()
        return out

    # ---------------------------------------------------------------------------------------------------------
    def validate(self) -> "Scene":
        """Check the whole scene; raise InputError naming the first bad field. Returns self."""
        if not self.materials:
            raise InputError("materials", "no material defined", "define at least one material")
        for name, m in self.materials.items():
            p = f"materials.{name}"
            fields.choice(m.type, f"{p}.type", BSDF_TYPES)
            m.albedo = spectra.colour(m.albedo, f"{p}.albedo", lo=0.0, hi=None if self.non_physical else 1.0,
                              what="albedo")
            for k, v in m.params.items():
                fields.number(v, f"{p}.{k}")
            from brdfs import get as _get_bsdf

            _get_bsdf(m.type).check_params(m, p)
        if not self.shapes and self.environment is None and not self.point_lights:
            raise InputError("shapes", "the scene is empty", "add a shape, a light or an environment")
        for i, sh in enumerate(self.shapes):
            p = f"shapes[{i}]"
            if sh.material not in self.materials:
                raise InputError(f"{p}.material", f"unknown material {sh.material!r}",
                                 "use one of " + ", ".join(self.materials))
            if isinstance(sh, Sphere):
                sh.center = fields.vec3(sh.center, f"{p}.center")
                sh.radius = fields.positive(sh.radius, f"{p}.radius")
                fields.choice(sh.orientation, f"{p}.orientation", ("outward", "inward"))
                if sh.cap_material is not None:
                    if sh.cap_material not in self.materials:
                        raise InputError(f"{p}.cap_material", f"unknown material {sh.cap_material!r}",
                                         "use one of " + ", ".join(self.materials))
                    sh.cap_axis = fields.direction(sh.cap_axis, f"{p}.cap_axis")
                    sh.cap_cos = fields.number(sh.cap_cos, f"{p}.cap_cos")
                    if not -1.0 <= sh.cap_cos <= 1.0:
                        raise InputError(f"{p}.cap_cos", f"{sh.cap_cos} is outside [-1, 1]",
                                         "give the cosine of the cap's half-angle")
            elif isinstance(sh, Disk):
                sh.center = fields.vec3(sh.center, f"{p}.center")
                sh.normal = fields.direction(sh.normal, f"{p}.normal")
                sh.radius = fields.positive(sh.radius, f"{p}.radius")
            elif isinstance(sh, Rectangle):
                sh.corner = fields.vec3(sh.corner, f"{p}.corner")
                sh.edge_u = fields.vec3(sh.edge_u, f"{p}.edge_u")
                sh.edge_v = fields.vec3(sh.edge_v, f"{p}.edge_v")
                if np.linalg.norm(np.cross(sh.edge_u, sh.edge_v)) == 0:
                    raise InputError(f"{p}.edge_v", "edges are parallel or zero", "give two independent edges")
            elif isinstance(sh, Mesh):
                _load_mesh(sh, p)
            else:
                raise InputError(p, f"unknown shape {type(sh).__name__}", "use sphere, disk, rectangle or mesh")
            if sh.motion is not None:
                validate_motion(sh.motion, f"{p}.motion")
                if sh.emission is not None and sh.emission.profile == "cap":
                    raise InputError(f"{p}.motion", "a cap emission profile cannot move yet",
                                     "use a uniform emission on a moving sphere")
            if sh.emission is not None:
                e, ep = sh.emission, f"{p}.emission"
                if e.modulation is not None:
                    validate_modulation(e.modulation, f"{ep}.modulation")
                e.radiance = spectra.colour(e.radiance, f"{ep}.radiance")
                fields.choice(e.profile, f"{ep}.profile", ("uniform", "cap"))
                e.axis = fields.direction(e.axis, f"{ep}.axis")
                e.cos_theta = fields.number(e.cos_theta, f"{ep}.cos_theta")
                if e.profile == "cap":
                    if not isinstance(sh, Sphere):
                        raise InputError(f"{ep}.profile", "a cap profile is defined on spheres only",
                                         "use \"uniform\" or put the emission on a sphere")
                    if not -1.0 <= e.cos_theta < 1.0:
                        raise InputError(f"{ep}.cos_theta", f"{e.cos_theta} is outside [-1, 1)",
                                         "give the cosine of the cap's half-angle, in [-1, 1)")
        for i, pl in enumerate(self.point_lights):
            pl.position = fields.vec3(pl.position, f"lights[{i}].position")
            if isinstance(pl.intensity, dict):
                raise InputError(f"lights[{i}].intensity", "point lights take a grey or RGB intensity",
                                 "give a number (a spectral scene treats it as a constant spectrum)")
            pl.intensity = spectra.colour(pl.intensity, f"lights[{i}].intensity", what="intensity")
        if self.environment is not None:
            self.environment.radiance = spectra.colour(self.environment.radiance, "environment.radiance")
        fields.choice(self.film.mode, "film.mode", ("auto", "rgb", "spectral"))
        self.film.bins = fields.integer(self.film.bins, "film.bins", lo=0, hi=470)
        if self.film.bins and not self.spectral:
            raise InputError("film.bins", "spectral bins need a spectral film",
                             "set \"film\": {\"mode\": \"spectral\"} or give a spectrum")
        if self.spectral:
            checks = [(m.albedo, f"materials.{k}.albedo") for k, m in self.materials.items()]
            checks += [(sh.emission.radiance, f"shapes[{i}].emission.radiance")
                       for i, sh in enumerate(self.shapes) if sh.emission is not None]
            checks += [(pl.intensity, f"lights[{i}].intensity") for i, pl in enumerate(self.point_lights)]
            if self.environment is not None:
                checks.append((self.environment.radiance, "environment.radiance"))
            for v, path in checks:
                if not isinstance(v, spectra.Spectrum) and len(set(v)) > 1:
                    raise InputError(path, "an RGB triple in a spectral scene has no defined spectrum",
                                     "give a grey value or a spectrum such as {\"spectrum\": \"constant\", ...}")
        it = self.integrator
        it.max_depth = fields.integer(it.max_depth, "integrator.max_depth", lo=-1, hi=100000)
        fields.boolean(it.nee, "integrator.nee")
        fields.choice(it.rr, "integrator.rr", ("off", "throughput"))
        it.rr_start = fields.integer(it.rr_start, "integrator.rr_start", lo=0)
        if it.max_depth < 0 and it.rr == "off":
            raise InputError("integrator.max_depth", "unbounded paths without Russian roulette never end",
                             "set max_depth >= 0 or rr to \"throughput\"")
        s = self.sensor
        if isinstance(s, Camera):
            fields.choice(s.type, "sensor.type", ("perspective", "orthographic", "probe"))
            s.position = fields.vec3(s.position, "sensor.position")
            s.look_at = fields.vec3(s.look_at, "sensor.look_at")
            s.up = fields.direction(s.up, "sensor.up")
            fwd = np.subtract(s.look_at, s.position)
            if np.linalg.norm(fwd) == 0:
                raise InputError("sensor.look_at", "equals the position", "look at a different point")
            if np.linalg.norm(np.cross(fwd / np.linalg.norm(fwd), s.up)) < 1e-9:
                raise InputError("sensor.up", "is parallel to the view direction", "give an up vector across it")
            s.fov = fields.number(s.fov, "sensor.fov")
            if not 0.0 < s.fov < 180.0:
                raise InputError("sensor.fov", f"{s.fov} is outside (0, 180)", "give a field of view in degrees")
            s.view_width = fields.positive(s.view_width, "sensor.view_width")
            s.width = fields.integer(s.width, "sensor.width", lo=1)
            s.height = fields.integer(s.height, "sensor.height", lo=1)
            s.shutter = validate_shutter(s.shutter)
        else:
            if s.count == 0:
                raise InputError("sensor.rays", "a probe sensor needs at least one probe",
                                 "add \"rays\" or \"irradiance\" entries")
            for i, r in enumerate(s.rays):
                r.origin = fields.vec3(r.origin, f"sensor.rays[{i}].origin")
                r.direction = fields.direction(r.direction, f"sensor.rays[{i}].direction")
            for i, q in enumerate(s.irradiance):
                q.point = fields.vec3(q.point, f"sensor.irradiance[{i}].point")
                q.normal = fields.direction(q.normal, f"sensor.irradiance[{i}].normal")
        return self

    # ---------------------------------------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """The JSON form of the scene (meshes given inline are written as vertex and face lists)."""
        def emission(e: Emission | None):
            if e is None:
                return None
            d = {"radiance": spectra.to_json(e.radiance)}
            if e.profile != "uniform":
                d.update(profile=e.profile, axis=list(e.axis), cos_theta=e.cos_theta)
            if e.two_sided:
                d["two_sided"] = True
            if e.modulation is not None:
                d["modulation"] = e.modulation.to_dict()
            return d

        shapes = []
        for sh in self.shapes:
            if isinstance(sh, Sphere):
                d = {"type": "sphere", "center": list(sh.center), "radius": sh.radius,
                     "orientation": sh.orientation}
                if sh.cap_material is not None:
                    d.update(cap_material=sh.cap_material, cap_axis=list(sh.cap_axis), cap_cos=sh.cap_cos)
            elif isinstance(sh, Disk):
                d = {"type": "disk", "center": list(sh.center), "normal": list(sh.normal), "radius": sh.radius}
            elif isinstance(sh, Rectangle):
                d = {"type": "rectangle", "corner": list(sh.corner), "edge_u": list(sh.edge_u),
                     "edge_v": list(sh.edge_v)}
            else:
                d = {"type": "mesh"}
                if sh.file is not None:
                    d["file"] = sh.file
                else:
                    d["vertices"] = np.asarray(sh.vertices).tolist()
                    d["faces"] = np.asarray(sh.faces).tolist()
                d.update(scale=sh.scale, translate=list(sh.translate), flip_normals=sh.flip_normals)
            d["material"] = sh.material
            if sh.emission is not None:
                d["emission"] = emission(sh.emission)
            if sh.motion is not None:
                d["motion"] = sh.motion.to_dict()
            shapes.append(d)
        if isinstance(self.sensor, Camera):
            c = self.sensor
            sensor = {"type": c.type, "position": list(c.position), "look_at": list(c.look_at), "up": list(c.up),
                      "width": c.width, "height": c.height}
            sensor["fov" if c.type == "perspective" else "view_width"] = (
                c.fov if c.type == "perspective" else c.view_width)
            if tuple(c.shutter) != (0.0, 0.0):
                sensor["shutter"] = list(c.shutter)
        else:
            sensor = {"type": "probe",
                      "rays": [{"origin": list(r.origin), "direction": list(r.direction)} for r in self.sensor.rays],
                      "irradiance": [{"point": list(q.point), "normal": list(q.normal)}
                                     for q in self.sensor.irradiance]}
        lights: list[dict] = [{"type": "point", "position": list(p.position), "intensity": list(p.intensity)}
                              for p in self.point_lights]
        if self.environment is not None:
            lights.append({"type": "environment", "radiance": spectra.to_json(self.environment.radiance)})
        it = self.integrator
        return {
            "name": self.name,
            "sensor": sensor,
            "materials": {k: {"type": m.type, "albedo": spectra.to_json(m.albedo), **m.params}
                          for k, m in self.materials.items()},
            "shapes": shapes,
            "lights": lights,
            "integrator": {"max_depth": it.max_depth, "nee": it.nee, "rr": it.rr, "rr_start": it.rr_start},
            "non_physical": self.non_physical,
            **({"film": {"mode": self.film.mode, "bins": self.film.bins}}
               if (self.film.mode, self.film.bins) != ("auto", 0) else {}),
        }


# --------------------------------------------------------------------------------------------------------------
# Meshes


def _load_mesh(m: Mesh, path: str, base_dir: Path | None = None) -> None:
    if m.vertices is None:
        if not m.file:
            raise InputError(f"{path}.file", "a mesh needs a file or vertices and faces", "give \"file\": \"x.obj\"")
        fpath = Path(m.file)
        if not fpath.is_absolute() and base_dir is not None:
            fpath = base_dir / fpath
        if not fpath.is_file():
            raise InputError(f"{path}.file", f"mesh file {str(fpath)!r} not found",
                             "give a path to an existing OBJ/PLY file, relative to the scene file")
        import trimesh

        try:
            tm = trimesh.load(str(fpath), force="mesh", process=False)
        except Exception as exc:  # trimesh raises many kinds
            raise InputError(f"{path}.file", f"cannot read {fpath.name}: {exc}", "give a valid OBJ/PLY mesh")
        m.vertices, m.faces = np.asarray(tm.vertices, np.float64), np.asarray(tm.faces, np.int64)
        m.file = str(fpath)
    v = np.asarray(m.vertices, dtype=np.float64)
    f = np.asarray(m.faces)
    if v.ndim != 2 or v.shape[1] != 3 or not np.isfinite(v).all():
        raise InputError(f"{path}.vertices", "expected finite (n, 3) positions", "check the mesh")
    if f.ndim != 2 or f.shape[1] != 3 or len(f) == 0 or f.min() < 0 or f.max() >= len(v):
        raise InputError(f"{path}.faces", "expected (m, 3) vertex indices in range", "check the mesh")
    m.vertices, m.faces = v, f.astype(np.int64)
    m.scale = fields.positive(m.scale, f"{path}.scale")
    m.translate = fields.vec3(m.translate, f"{path}.translate")
    fields.boolean(m.flip_normals, f"{path}.flip_normals")


# --------------------------------------------------------------------------------------------------------------
# JSON


def _emission_from(d: Any, path: str) -> Emission | None:
    if d is None:
        return None
    d = fields.obj(d, path, ("radiance", "profile", "axis", "cos_theta", "two_sided", "modulation"), ("radiance",))
    return Emission(radiance=d["radiance"], profile=d.get("profile", "uniform"), axis=d.get("axis", (0, 0, 1)),
                    cos_theta=d.get("cos_theta", 0.0), two_sided=fields.boolean(d.get("two_sided", False),
                                                                       f"{path}.two_sided"),
                    modulation=modulation_from(d.get("modulation"), f"{path}.modulation"))


def scene_from_dict(d: Any, base_dir: Path | None = None, name: str = "scene") -> Scene:
    """Build and validate a Scene from its JSON form. ``base_dir`` resolves relative mesh paths."""
    d = fields.obj(d, "", ("name", "sensor", "camera", "materials", "shapes", "lights", "integrator", "non_physical",
                     "film"))
    non_physical = fields.boolean(d.get("non_physical", False), "non_physical")
    mats: dict[str, Material] = {}
    md = d.get("materials", {"default": {"type": "lambert", "albedo": 0.5}})
    if not isinstance(md, dict):
        raise InputError("materials", "expected an object of named materials", "write {\"white\": {...}}")
    for k, m in md.items():
        p = f"materials.{k}"
        if not isinstance(m, dict):
            raise InputError(p, "expected a JSON object", "write {\"type\": \"lambert\", \"albedo\": 0.5}")
        typ = fields.choice(m.get("type", "lambert"), f"{p}.type", BSDF_TYPES)
        from brdfs import get as _get_bsdf

        allowed = ("type", "albedo") + tuple(_get_bsdf(typ).params)
        fields.obj(m, p, allowed)
        mats[k] = Material(type=typ, albedo=m.get("albedo", 0.5),
                           params={q: m[q] for q in m if q not in ("type", "albedo")})
    shapes: list = []
    sl = d.get("shapes", [])
    if not isinstance(sl, list):
        raise InputError("shapes", "expected a list", "write [{\"type\": \"sphere\", ...}]")
    for i, s in enumerate(sl):
        p = f"shapes[{i}]"
        if not isinstance(s, dict) or "type" not in s:
            raise InputError(f"{p}.type", "missing", "give sphere, disk, rectangle or mesh")
        typ = fields.choice(s["type"], f"{p}.type", ("sphere", "disk", "rectangle", "mesh"))
        common = ("type", "material", "emission", "motion")
        mat = s.get("material", next(iter(mats)) if mats else "default")
        em = _emission_from(s.get("emission"), f"{p}.emission")
        if typ == "sphere":
            fields.obj(s, p, common + ("center", "radius", "orientation", "cap_material", "cap_axis", "cap_cos"))
            shapes.append(Sphere(center=s.get("center", (0, 0, 0)), radius=s.get("radius", 1.0),
                                 orientation=s.get("orientation", "outward"), material=mat, emission=em,
                                 cap_material=s.get("cap_material"), cap_axis=s.get("cap_axis", (0, 0, 1)),
                                 cap_cos=s.get("cap_cos", 1.0)))
        elif typ == "disk":
            fields.obj(s, p, common + ("center", "normal", "radius"))
            shapes.append(Disk(center=s.get("center", (0, 0, 0)), normal=s.get("normal", (0, 0, 1)),
                               radius=s.get("radius", 1.0), material=mat, emission=em))
        elif typ == "rectangle":
            fields.obj(s, p, common + ("corner", "edge_u", "edge_v"))
            shapes.append(Rectangle(corner=s.get("corner", (0, 0, 0)), edge_u=s.get("edge_u", (1, 0, 0)),
                                    edge_v=s.get("edge_v", (0, 1, 0)), material=mat, emission=em))
        else:
            fields.obj(s, p, common + ("file", "vertices", "faces", "scale", "translate", "flip_normals"))
            mesh = Mesh(file=s.get("file"), vertices=None, faces=None, scale=s.get("scale", 1.0),
                        translate=s.get("translate", (0, 0, 0)), flip_normals=s.get("flip_normals", False),
                        material=mat, emission=em)
            if "vertices" in s or "faces" in s:
                try:
                    mesh.vertices = np.asarray(s.get("vertices"), dtype=np.float64)
                    mesh.faces = np.asarray(s.get("faces"), dtype=np.int64)
                except (TypeError, ValueError):
                    raise InputError(f"{p}.vertices", "expected lists of numbers", "check the inline mesh")
            _load_mesh(mesh, p, base_dir)
            shapes.append(mesh)
        shapes[-1].motion = motion_from(s.get("motion"), f"{p}.motion")
    points: list[PointLight] = []
    env = None
    ll = d.get("lights", [])
    if not isinstance(ll, list):
        raise InputError("lights", "expected a list", "write [{\"type\": \"point\", ...}]")
    for i, l in enumerate(ll):
        p = f"lights[{i}]"
        if not isinstance(l, dict) or "type" not in l:
            raise InputError(f"{p}.type", "missing", "give point or environment")
        typ = fields.choice(l["type"], f"{p}.type", ("point", "environment"))
        if typ == "point":
            fields.obj(l, p, ("type", "position", "intensity"), ("position", "intensity"))
            points.append(PointLight(position=l["position"], intensity=l["intensity"]))
        else:
            fields.obj(l, p, ("type", "radiance"), ("radiance",))
            if env is not None:
                raise InputError(p, "a second environment", "keep one environment light")
            env = Environment(radiance=l["radiance"])
    it = fields.obj(d.get("integrator", {}), "integrator", ("max_depth", "nee", "rr", "rr_start"))
    integ = Integrator(max_depth=it.get("max_depth", -1), nee=it.get("nee", False), rr=it.get("rr", "throughput"),
                       rr_start=it.get("rr_start", 1))
    sd = d.get("sensor", d.get("camera", {}))
    sd = fields.obj(sd, "sensor", ("type", "position", "look_at", "up", "fov", "view_width", "width", "height", "rays",
                             "irradiance", "shutter"))
    if sd.get("type", "perspective") == "probe":
        fields.obj(sd, "sensor", ("type", "rays", "irradiance"))
        rays = []
        for i, r in enumerate(sd.get("rays", [])):
            fields.obj(r, f"sensor.rays[{i}]", ("origin", "direction"), ("origin", "direction"))
            rays.append(RadianceProbe(r["origin"], r["direction"]))
        irr = []
        for i, q in enumerate(sd.get("irradiance", [])):
            fields.obj(q, f"sensor.irradiance[{i}]", ("point", "normal"), ("point", "normal"))
            irr.append(IrradianceProbe(q["point"], q["normal"]))
        sensor: Camera | Probe = Probe(rays=rays, irradiance=irr)
    else:
        for k in ("rays", "irradiance"):
            if k in sd:
                raise InputError(f"sensor.{k}", "only a probe sensor has probes", "set \"type\": \"probe\"")
        c = Camera()
        sensor = Camera(type=sd.get("type", c.type), position=sd.get("position", c.position),
                        look_at=sd.get("look_at", c.look_at), up=sd.get("up", c.up), fov=sd.get("fov", c.fov),
                        view_width=sd.get("view_width", c.view_width), width=sd.get("width", c.width),
                        height=sd.get("height", c.height), shutter=sd.get("shutter", c.shutter))
    nm = d.get("name", name)
    if not isinstance(nm, str):
        raise InputError("name", "expected a string", "give the scene a name")
    fd = fields.obj(d.get("film", {}), "film", ("mode", "bins"))
    film = Film(mode=fd.get("mode", "auto"), bins=fd.get("bins", 0))
    return Scene(sensor=sensor, shapes=shapes, materials=mats, point_lights=points, environment=env,
                 integrator=integ, non_physical=non_physical, name=nm, film=film).validate()


def read_scene_json(path: str | os.PathLike) -> dict:
    """The JSON object of a scene file; errors name the file and the syntax position."""
    p = Path(path)
    if not p.is_file():
        raise InputError("SCENE", f"file {str(p)!r} not found", "give a scene .json file or a case name")
    try:
        d = json.loads(p.read_text())
    except json.JSONDecodeError as exc:
        raise InputError(p.name, f"malformed JSON at line {exc.lineno} column {exc.colno}: {exc.msg}",
                         "fix the JSON syntax")
    except UnicodeDecodeError:
        raise InputError(p.name, "not a text file", "give a UTF-8 JSON scene file")
    if not isinstance(d, dict):
        raise InputError(p.name, "the top level is not an object", "write the scene as {\"shapes\": [...], ...}")
    return d


def load_scene(path: str | os.PathLike, sets: list[tuple[str, Any]] = ()) -> Scene:
    """Read a scene JSON file, apply ``--set`` overrides (dotted paths), build and validate it."""
    p = Path(path)
    d = read_scene_json(p)
    for k, v in sets:
        set_path(d, k, v)
    return scene_from_dict(d, base_dir=p.parent, name=p.stem)


def set_path(d: dict, dotted: str, value: Any) -> None:
    """Apply ``--set a.b[2].c=value`` to a JSON dict (used for scene files)."""
    import re

    parts = re.findall(r"[^.\[\]]+|\[\d+\]", dotted)
    if not parts:
        raise InputError("--set", f"empty key in {dotted!r}", "write --set key=value")
    cur: Any = d
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        key: Any = int(part[1:-1]) if part.startswith("[") else part
        if isinstance(key, int):
            if not isinstance(cur, list) or key >= len(cur):
                raise InputError("--set", f"{dotted}: no element {key}", "index an existing list element")
        elif not isinstance(cur, dict):
            raise InputError("--set", f"{dotted}: {part!r} is not inside an object", "check the key path")
        if last:
            cur[key] = value
        else:
            if isinstance(key, str) and key not in cur:
                cur[key] = {}
            cur = cur[key]
