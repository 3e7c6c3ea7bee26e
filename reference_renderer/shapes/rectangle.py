"""The rectangle: the parallelogram corner + a·edge_u + b·edge_v, a, b ∈ [0, 1]; its normal (its front) is
edge_u × edge_v. Device record: layout.RECT_STRIDE reals (kernels/shape_rect.cl) with the unit normal, the
dual edges (for a, b by dot products) and the area."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import fields, layout
from ..errors import InputError
from ..motion import Motion
from .base import AnalyticShape, Emission, PackContext, Vec3, prim_id


@dataclass
class Rectangle(AnalyticShape):
    """The parallelogram corner + a·edge_u + b·edge_v, a, b ∈ [0, 1]; its normal is edge_u × edge_v."""

    corner: Vec3 = (0.0, 0.0, 0.0)
    edge_u: Vec3 = (1.0, 0.0, 0.0)
    edge_v: Vec3 = (0.0, 1.0, 0.0)
    material: str = "default"
    emission: Emission | None = None
    motion: Motion | None = None

    kind = "rectangle"
    keys = ("corner", "edge_u", "edge_v")
    records = layout.SHAPE_RECORDS["rectangle"]

    @classmethod
    def from_json(cls, d, path, material, emission, base_dir):
        return cls(corner=d.get("corner", (0, 0, 0)), edge_u=d.get("edge_u", (1, 0, 0)),
                   edge_v=d.get("edge_v", (0, 1, 0)), material=material, emission=emission)

    def own_json(self) -> dict:
        return {"corner": list(self.corner), "edge_u": list(self.edge_u), "edge_v": list(self.edge_v)}

    def check(self, path, materials):
        self.corner = fields.vec3(self.corner, f"{path}.corner")
        self.edge_u = fields.vec3(self.edge_u, f"{path}.edge_u")
        self.edge_v = fields.vec3(self.edge_v, f"{path}.edge_v")
        if np.linalg.norm(np.cross(self.edge_u, self.edge_v)) == 0:
            raise InputError(f"{path}.edge_v", "edges are parallel or zero", "give two independent edges")

    def rescale(self, s):
        sv = lambda v: tuple(s * c for c in v)  # noqa: E731
        self.corner, self.edge_u, self.edge_v = sv(self.corner), sv(self.edge_u), sv(self.edge_v)

    def limit_checks(self, path):
        out = [("coords", self.corner, f"{path}.corner")]
        for k in ("edge_u", "edge_v"):
            e = getattr(self, k)
            out += [("coords", e, f"{path}.{k}"), ("length", float(np.linalg.norm(e)), f"{path}.{k}")]
        return out

    def record(self, i: int, ctx: PackContext) -> list[float]:
        u, v = np.asarray(self.edge_u, np.float64), np.asarray(self.edge_v, np.float64)
        c = np.cross(u, v)
        a = float(np.linalg.norm(c))
        n = c / a
        vn, nu = np.cross(v, n), np.cross(n, u)
        ud, vd = vn / np.dot(u, vn), nu / np.dot(v, nu)
        e = ctx.add_emitter(self.emission, prim_id(self.records.prim, i), a, self.corner) if self.emission else -1
        return [*self.corner, *u, *v, *n, *ud, *vd, a, ctx.mat_index[self.material], e]

    def on_surface(self, x, tol):
        u, v = np.asarray(self.edge_u, np.float64), np.asarray(self.edge_v, np.float64)
        c = np.cross(u, v)
        n = c / np.linalg.norm(c)
        q = x - self.corner
        h = q @ n
        size = max(np.linalg.norm(u), np.linalg.norm(v))
        ab = np.linalg.lstsq(np.stack([u, v], 1), (q - h[:, None] * n).T, rcond=None)[0].T   # (N, 2)
        return (np.abs(h) <= tol * size) & (ab >= -tol).all(1) & (ab <= 1 + tol).all(1)
