"""What every shape kind shares: the area emission on it, its JSON keys, the checks of its material, motion and
emission, and the context its device records are packed into.

A shape kind is a dataclass deriving from `Shape` in a module of its own (sphere.py, disk.py, rectangle.py,
mesh.py) that reads its own keys (`from_json`), checks them (`check`), multiplies its lengths (`rescale`), writes
them back (`own_json`), packs its device records (`pack`), says what the tracer must compile for it
(`features`) and which of its numbers the working precision must represent (`limit_checks`). The registry in
shapes/__init__.py maps each JSON ``type`` to its class.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, ClassVar

import numpy as np

from .. import fields, layout, spectra
from ..errors import InputError
from ..motion import Modulation, modulation_from, validate_modulation, validate_motion

Vec3 = tuple[float, float, float]
COMMON_KEYS = ("type", "material", "emission", "motion")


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

    @classmethod
    def from_json(cls, d: Any, path: str) -> "Emission | None":
        if d is None:
            return None
        d = fields.obj(d, path, ("radiance", "profile", "axis", "cos_theta", "two_sided", "modulation"),
                       ("radiance",))
        return cls(radiance=d["radiance"], profile=d.get("profile", "uniform"), axis=d.get("axis", (0, 0, 1)),
                   cos_theta=d.get("cos_theta", 0.0),
                   two_sided=fields.boolean(d.get("two_sided", False), f"{path}.two_sided"),
                   modulation=modulation_from(d.get("modulation"), f"{path}.modulation"))

    def validate(self, path: str, cap_allowed: bool) -> None:
        if self.modulation is not None:
            validate_modulation(self.modulation, f"{path}.modulation")
        self.radiance = spectra.colour(self.radiance, f"{path}.radiance")
        fields.choice(self.profile, f"{path}.profile", ("uniform", "cap"))
        self.axis = fields.direction(self.axis, f"{path}.axis")
        self.cos_theta = fields.number(self.cos_theta, f"{path}.cos_theta")
        if self.profile == "cap":
            if not cap_allowed:
                raise InputError(f"{path}.profile", "a cap profile is defined on spheres only",
                                 "use \"uniform\" or put the emission on a sphere")
            if not -1.0 <= self.cos_theta < 1.0:
                raise InputError(f"{path}.cos_theta", f"{self.cos_theta} is outside [-1, 1)",
                                 "give the cosine of the cap's half-angle, in [-1, 1)")

    def to_dict(self) -> dict:
        d = {"radiance": spectra.to_json(self.radiance)}
        if self.profile != "uniform":
            d.update(profile=self.profile, axis=list(self.axis), cos_theta=self.cos_theta)
        if self.two_sided:
            d["two_sided"] = True
        if self.modulation is not None:
            d["modulation"] = self.modulation.to_dict()
        return d


def unit(v) -> np.ndarray:
    """``v`` divided by its length, in float64 (the records' unit normals and directions)."""
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v)


def prim_id(kind: int, i: int) -> int:
    """A primitive's id on the device: its kind (layout.PRIM_*) in the top bits, its index below."""
    return (kind << layout.PRIM_SHIFT) | i


@dataclass
class PackContext:
    """What the shapes' packers share: each colour value's device form (pack.py), the materials' indices, and
    the emitter table (layout.EMITTER_STRIDE reals and layout.EMITTER_INFO ints per emitter, the triangles and
    CDFs of the emitting meshes, each emitter's L_e(t) modulation or None)."""

    colour_of: Callable
    mat_index: dict[str, int]
    emit_rec: list = field(default_factory=list)
    emit_info: list = field(default_factory=list)
    emit_tris: list = field(default_factory=list)
    emit_cdf: list = field(default_factory=list)
    emit_mod: list = field(default_factory=list)

    def add_emitter(self, em: Emission, prim: int, area: float, center=(0, 0, 0), count: int = 0) -> int:
        """Append an area emitter (kernels/emitters.cl); its index."""
        r = np.zeros(layout.EMITTER_STRIDE)
        r[layout.EMIT_RADIANCE:layout.EMIT_RADIANCE + 3] = self.colour_of(em.radiance, False)
        r[layout.EMIT_AXIS:layout.EMIT_AXIS + 3] = em.axis
        r[layout.EMIT_COS_CAP] = em.cos_theta
        r[layout.EMIT_AREA_SLOT] = area
        r[layout.EMIT_CENTER:layout.EMIT_CENTER + 3] = center
        r[layout.EMIT_TWO_SIDED] = 1.0 if em.two_sided else 0.0
        self.emit_rec.append(r)
        self.emit_info.append([layout.EMIT_AREA, prim,
                               layout.PROFILE_CAP if em.profile == "cap" else layout.PROFILE_UNIFORM, count])
        self.emit_mod.append(em.modulation)
        return len(self.emit_rec) - 1


class Shape:
    """The interface of a shape kind (module docstring). Subclasses are dataclasses with the fields ``material``,
    ``emission`` and ``motion`` besides their own."""

    kind: ClassVar[str]                 # the JSON "type"
    keys: ClassVar[tuple[str, ...]]     # its own JSON keys, besides COMMON_KEYS
    cap_emission: ClassVar[bool] = False   # may carry a cap emission profile

    material: str
    emission: Emission | None
    motion: Any

    # --- JSON ----------------------------------------------------------------------------------------------
    @classmethod
    def from_json(cls, d: dict, path: str, material: str, emission: Emission | None, base_dir) -> "Shape":
        """The shape from its JSON object ``d`` (keys already checked against COMMON_KEYS + keys)."""
        raise NotImplementedError

    def own_json(self) -> dict:
        """Its own keys' JSON values, in the order to_dict writes them."""
        raise NotImplementedError

    def to_dict(self) -> dict:
        d = {"type": self.kind, **self.own_json(), "material": self.material}
        if self.emission is not None:
            d["emission"] = self.emission.to_dict()
        if self.motion is not None:
            d["motion"] = self.motion.to_dict()
        return d

    # --- model ---------------------------------------------------------------------------------------------
    def check(self, path: str, materials: dict) -> None:
        """Check (and normalise) its own fields."""
        raise NotImplementedError

    def validate(self, path: str, materials: dict) -> None:
        if self.material not in materials:
            raise InputError(f"{path}.material", f"unknown material {self.material!r}",
                             "use one of " + ", ".join(materials))
        self.check(path, materials)
        if self.motion is not None:
            validate_motion(self.motion, f"{path}.motion")
            if self.emission is not None and self.emission.profile == "cap":
                raise InputError(f"{path}.motion", "a cap emission profile cannot move yet",
                                 "use a uniform emission on a moving sphere")
        if self.emission is not None:
            self.emission.validate(f"{path}.emission", self.cap_emission)

    def rescale(self, s: float) -> None:
        """Multiply its own lengths by ``s`` in place (its motion is scaled by the caller)."""
        raise NotImplementedError

    def materials_used(self) -> tuple[str, ...]:
        return (self.material,)

    def limit_checks(self, path: str) -> list[tuple[str, Any, str]]:
        """("coords", array, field) and ("length", value, field) for limits.py, in the order they are checked."""
        raise NotImplementedError

    # --- device --------------------------------------------------------------------------------------------
    @classmethod
    def features(cls, shapes: list) -> dict:
        """The Features fields that ``shapes`` (all of this kind) need."""
        raise NotImplementedError

    @classmethod
    def pack(cls, shapes: list, ctx: PackContext, out) -> None:
        """Pack the records of ``shapes`` (all of this kind, in scene order) into ``out`` (a pack.Packed)."""
        raise NotImplementedError


class AnalyticShape(Shape):
    """A shape the tracer intersects in closed form: one record of ``stride`` reals per shape in the buffer
    ``buffer``, its count a compile-time constant (``count`` of Features: N_SPHERES, ...)."""

    records: ClassVar["layout.Records"]   # its primitive kind, stride, buffer and count (layout.SHAPE_RECORDS)

    def record(self, i: int, ctx: PackContext) -> list[float]:
        """The device record of the i-th shape of this kind (its emitter added to ctx first)."""
        raise NotImplementedError

    def on_surface(self, x: np.ndarray, tol: float) -> np.ndarray:
        """Which of the points x (N, 3) lie on the surface, to relative tolerance ``tol``."""
        raise NotImplementedError

    @classmethod
    def features(cls, shapes: list) -> dict:
        return {cls.records.count: len(shapes)}

    @classmethod
    def pack(cls, shapes: list, ctx: PackContext, out) -> None:
        rec = np.zeros((max(len(shapes), 1), cls.records.stride))
        for i, sh in enumerate(shapes):
            r = sh.record(i, ctx)
            rec[i, :len(r)] = r
        out.reals[cls.records.buffer] = rec
        out.counts[cls.records.count] = len(shapes)
