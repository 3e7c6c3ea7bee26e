"""The disk: centre, unit normal (its front), radius. Device record: layout.DISK_STRIDE reals
(kernels/shape_disk.cl), its area πR² beside it for NEE."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import fields, layout
from ..motion import Motion
from .base import AnalyticShape, Emission, PackContext, Vec3, prim_id, unit


@dataclass
class Disk(AnalyticShape):
    center: Vec3 = (0.0, 0.0, 0.0)
    normal: Vec3 = (0.0, 0.0, 1.0)
    radius: float = 1.0
    material: str = "default"
    emission: Emission | None = None
    motion: Motion | None = None

    kind = "disk"
    keys = ("center", "normal", "radius")
    records = layout.SHAPE_RECORDS["disk"]

    @classmethod
    def from_json(cls, d, path, material, emission, base_dir):
        return cls(center=d.get("center", (0, 0, 0)), normal=d.get("normal", (0, 0, 1)),
                   radius=d.get("radius", 1.0), material=material, emission=emission)

    def own_json(self) -> dict:
        return {"center": list(self.center), "normal": list(self.normal), "radius": self.radius}

    def check(self, path, materials):
        self.center = fields.vec3(self.center, f"{path}.center")
        self.normal = fields.direction(self.normal, f"{path}.normal")
        self.radius = fields.positive(self.radius, f"{path}.radius")

    def rescale(self, s):
        self.center, self.radius = tuple(s * c for c in self.center), self.radius * s

    def limit_checks(self, path):
        return [("coords", self.center, f"{path}.center"), ("length", self.radius, f"{path}.radius")]

    def record(self, i: int, ctx: PackContext) -> list[float]:
        a = np.pi * self.radius ** 2
        e = ctx.add_emitter(self.emission, prim_id(self.records.prim, i), a, self.center) if self.emission else -1
        return [*self.center, *unit(self.normal), self.radius, ctx.mat_index[self.material], e, a, 0, 0]

    def on_surface(self, x, tol):
        n = unit(self.normal)
        q = x - self.center
        h = q @ n
        return (np.abs(h) <= tol * self.radius) & (np.linalg.norm(q - h[:, None] * n, axis=1)
                                                   <= self.radius * (1 + tol))
