"""The sphere: centre, radius, and which side its normal (hence its front and its emission) faces.

Its device record is layout.SPHERE_STRIDE reals (kernels/shape_sphere.cl); an optional second material covers
the cap where (x − centre)/R · cap_axis ≥ cap_cos (a port, a patch). A cap emission emits on the cap
cos θ ≥ cos_theta about the emission's axis, of area 2πR²(1 − cos_theta).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import fields, layout
from ..errors import InputError
from ..motion import Motion
from .base import AnalyticShape, Emission, PackContext, Vec3, prim_id


@dataclass
class Sphere(AnalyticShape):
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

    kind = "sphere"
    keys = ("center", "radius", "orientation", "cap_material", "cap_axis", "cap_cos")
    cap_emission = True
    records = layout.SHAPE_RECORDS["sphere"]

    @classmethod
    def from_json(cls, d, path, material, emission, base_dir):
        return cls(center=d.get("center", (0, 0, 0)), radius=d.get("radius", 1.0),
                   orientation=d.get("orientation", "outward"), material=material, emission=emission,
                   cap_material=d.get("cap_material"), cap_axis=d.get("cap_axis", (0, 0, 1)),
                   cap_cos=d.get("cap_cos", 1.0))

    def own_json(self) -> dict:
        d = {"center": list(self.center), "radius": self.radius, "orientation": self.orientation}
        if self.cap_material is not None:
            d.update(cap_material=self.cap_material, cap_axis=list(self.cap_axis), cap_cos=self.cap_cos)
        return d

    def check(self, path, materials):
        self.center = fields.vec3(self.center, f"{path}.center")
        self.radius = fields.positive(self.radius, f"{path}.radius")
        fields.choice(self.orientation, f"{path}.orientation", ("outward", "inward"))
        if self.cap_material is not None:
            if self.cap_material not in materials:
                raise InputError(f"{path}.cap_material", f"unknown material {self.cap_material!r}",
                                 "use one of " + ", ".join(materials))
            self.cap_axis = fields.direction(self.cap_axis, f"{path}.cap_axis")
            self.cap_cos = fields.number(self.cap_cos, f"{path}.cap_cos")
            if not -1.0 <= self.cap_cos <= 1.0:
                raise InputError(f"{path}.cap_cos", f"{self.cap_cos} is outside [-1, 1]",
                                 "give the cosine of the cap's half-angle")

    def rescale(self, s):
        self.center, self.radius = tuple(s * c for c in self.center), self.radius * s

    def materials_used(self):
        return (self.material,) + ((self.cap_material,) if self.cap_material is not None else ())

    def limit_checks(self, path):
        return [("coords", self.center, f"{path}.center"), ("length", self.radius, f"{path}.radius")]

    @classmethod
    def features(cls, shapes):
        return {cls.records.count: len(shapes), "sphere_caps": any(s.cap_material is not None for s in shapes)}

    def record(self, i: int, ctx: PackContext) -> list[float]:
        e = -1
        if self.emission is not None:
            a = 4 * np.pi * self.radius ** 2
            if self.emission.profile == "cap":
                a = 2 * np.pi * self.radius ** 2 * (1 - self.emission.cos_theta)
            e = ctx.add_emitter(self.emission, prim_id(self.records.prim, i), a, self.center)
        cap = ctx.mat_index[self.cap_material] if self.cap_material is not None else -1
        return [*self.center, self.radius, -1.0 if self.orientation == "inward" else 1.0,
                ctx.mat_index[self.material], e, cap, *self.cap_axis, self.cap_cos]

    def on_surface(self, x, tol):
        return np.abs(np.linalg.norm(x - self.center, axis=1) - self.radius) <= tol * self.radius
