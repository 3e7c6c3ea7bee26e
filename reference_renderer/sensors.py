"""The sensors: a camera (perspective or orthographic) or a set of probes. Each reads its JSON keys, checks them,
multiplies its lengths, writes itself back, packs its device record (layout.CAMERA_STRIDE reals, or
layout.PROBE_STRIDE per probe: kernels/camera.cl) and lists the coordinates the working precision must hold."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import fields, layout
from .errors import InputError
from .motion import validate_shutter
from .shapes import unit

Vec3 = tuple[float, float, float]
KEYS = ("type", "position", "look_at", "up", "fov", "view_width", "width", "height", "rays", "irradiance",
        "shutter")   # the keys of either sensor; each refuses the other's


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

    @classmethod
    def from_json(cls, sd: dict) -> "Camera":
        for k in ("rays", "irradiance"):
            if k in sd:
                raise InputError(f"sensor.{k}", "only a probe sensor has probes", "set \"type\": \"probe\"")
        c = cls()
        return cls(type=sd.get("type", c.type), position=sd.get("position", c.position),
                   look_at=sd.get("look_at", c.look_at), up=sd.get("up", c.up), fov=sd.get("fov", c.fov),
                   view_width=sd.get("view_width", c.view_width), width=sd.get("width", c.width),
                   height=sd.get("height", c.height), shutter=sd.get("shutter", c.shutter))

    def to_dict(self) -> dict:
        d = {"type": self.type, "position": list(self.position), "look_at": list(self.look_at), "up": list(self.up),
             "width": self.width, "height": self.height}
        d["fov" if self.type == "perspective" else "view_width"] = (
            self.fov if self.type == "perspective" else self.view_width)
        if tuple(self.shutter) != (0.0, 0.0):
            d["shutter"] = list(self.shutter)
        return d

    def validate(self) -> None:
        fields.choice(self.type, "sensor.type", ("perspective", "orthographic", "probe"))
        self.position = fields.vec3(self.position, "sensor.position")
        self.look_at = fields.vec3(self.look_at, "sensor.look_at")
        self.up = fields.direction(self.up, "sensor.up")
        fwd = np.subtract(self.look_at, self.position)
        if np.linalg.norm(fwd) == 0:
            raise InputError("sensor.look_at", "equals the position", "look at a different point")
        if np.linalg.norm(np.cross(fwd / np.linalg.norm(fwd), self.up)) < 1e-9:
            raise InputError("sensor.up", "is parallel to the view direction", "give an up vector across it")
        self.fov = fields.number(self.fov, "sensor.fov")
        if not 0.0 < self.fov < 180.0:
            raise InputError("sensor.fov", f"{self.fov} is outside (0, 180)", "give a field of view in degrees")
        self.view_width = fields.positive(self.view_width, "sensor.view_width")
        self.width = fields.integer(self.width, "sensor.width", lo=1)
        self.height = fields.integer(self.height, "sensor.height", lo=1)
        self.shutter = validate_shutter(self.shutter)

    def rescale(self, s: float) -> None:
        self.position, self.look_at = tuple(s * c for c in self.position), tuple(s * c for c in self.look_at)
        self.view_width *= s

    def limit_checks(self) -> list:
        out = [("coords", self.position, "sensor.position"), ("coords", self.look_at, "sensor.look_at")]
        if self.type == "orthographic":
            out.append(("length", self.view_width, "sensor.view_width"))
        return out

    def record(self, surfaces_under: Callable) -> np.ndarray:
        """Type, position, the frame (forward, right, up), the half extents of the image plane at distance 1
        (perspective) or of the window (orthographic), and the pixel sizes 2h/W, 2h/H."""
        cam = np.zeros(layout.CAMERA_STRIDE)
        pos = np.asarray(self.position, np.float64)
        fwd = unit(np.subtract(self.look_at, pos))
        right = unit(np.cross(fwd, self.up))
        up = np.cross(right, fwd)
        aspect = self.width / self.height
        if self.type == "perspective":
            hy = np.tan(np.radians(self.fov) / 2)
            hx = hy * aspect
        else:
            hx = self.view_width / 2
            hy = hx / aspect
        cam[0] = layout.CAMERA_PERSPECTIVE_ID if self.type == "perspective" else layout.CAMERA_ORTHOGRAPHIC_ID
        cam[1:4], cam[4:7], cam[7:10], cam[10:13], cam[13], cam[14] = pos, fwd, right, up, hx, hy
        cam[15], cam[16] = 2 * hx / self.width, 2 * hy / self.height
        return cam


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

    type = "probe"
    shutter = (0.0, 0.0)   # probes see one instant

    @property
    def count(self) -> int:
        return len(self.rays) + len(self.irradiance)

    @property
    def width(self) -> int:   # the output is one row of one "pixel" per probe
        return self.count

    @property
    def height(self) -> int:
        return 1

    @classmethod
    def from_json(cls, sd: dict) -> "Probe":
        fields.obj(sd, "sensor", ("type", "rays", "irradiance"))
        rays = []
        for i, r in enumerate(sd.get("rays", [])):
            fields.obj(r, f"sensor.rays[{i}]", ("origin", "direction"), ("origin", "direction"))
            rays.append(RadianceProbe(r["origin"], r["direction"]))
        irr = []
        for i, q in enumerate(sd.get("irradiance", [])):
            fields.obj(q, f"sensor.irradiance[{i}]", ("point", "normal"), ("point", "normal"))
            irr.append(IrradianceProbe(q["point"], q["normal"]))
        return cls(rays=rays, irradiance=irr)

    def to_dict(self) -> dict:
        return {"type": "probe",
                "rays": [{"origin": list(r.origin), "direction": list(r.direction)} for r in self.rays],
                "irradiance": [{"point": list(q.point), "normal": list(q.normal)} for q in self.irradiance]}

    def validate(self) -> None:
        if self.count == 0:
            raise InputError("sensor.rays", "a probe sensor needs at least one probe",
                             "add \"rays\" or \"irradiance\" entries")
        for i, r in enumerate(self.rays):
            r.origin = fields.vec3(r.origin, f"sensor.rays[{i}].origin")
            r.direction = fields.direction(r.direction, f"sensor.rays[{i}].direction")
        for i, q in enumerate(self.irradiance):
            q.point = fields.vec3(q.point, f"sensor.irradiance[{i}].point")
            q.normal = fields.direction(q.normal, f"sensor.irradiance[{i}].normal")

    def rescale(self, s: float) -> None:
        for r in self.rays:
            r.origin = tuple(s * c for c in r.origin)
        for p in self.irradiance:
            p.point = tuple(s * c for c in p.point)

    def limit_checks(self) -> list:
        return ([("coords", r.origin, f"sensor.rays[{i}].origin") for i, r in enumerate(self.rays)]
                + [("coords", q.point, f"sensor.irradiance[{i}].point") for i, q in enumerate(self.irradiance)])

    def record(self, surfaces_under: Callable) -> np.ndarray:
        """One record per probe: kind, origin or point, unit direction or normal, and for an irradiance probe
        the primitive it sits on (``surfaces_under``: kind and index, or −1), which its rays skip."""
        sensor = np.zeros((self.count, layout.PROBE_STRIDE))
        for i, r in enumerate(self.rays):
            sensor[i] = [0, *r.origin, *unit(r.direction), 0]
        if self.irradiance:
            at = np.array([q.point for q in self.irradiance], np.float64)
            up = np.array([q.normal for q in self.irradiance], np.float64)
            kind, index = surfaces_under(at)
            sensor[len(self.rays):] = np.column_stack([np.where(kind >= 0, 2 + kind, 1), at,
                                                       up / np.linalg.norm(up, axis=1, keepdims=True), index])
        return sensor
