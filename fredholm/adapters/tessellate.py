r"""Each shape kind as the triangle mesh an outside renderer without analytic primitives is sent.

A sphere becomes an icosphere (trimesh's: an icosahedron subdivided `subdivisions` times, every vertex on the
sphere, flat triangles in between, so the mesh is the convex polyhedron inscribed in the sphere), a disk an
inscribed regular `segments`-gon fan, a rectangle two triangles (exact), a mesh itself (exact). `Shape` is the
result: vertices and faces wound counter-clockwise seen from its front, with the analytic description beside it
and whether the mesh is exact. Whether a case's closed form survives the meshing is the case's own argument (its
``TESSELLATION`` and ``tessellated`` hooks, analytic_cases/case.py; fredholm/adapters/model.py applies them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# icosphere subdivisions for a sphere: 4 gives 5120 triangles (20·4⁴), whose inscribed polyhedron's projected
# area is 0.3 % below the disk's (the coverage change convex_furnace's `tessellated` accounts for)
SPHERE_SUBDIVISIONS = 4
# an inscribed regular polygon for a disk: 256 sides, 0.01 % less area than the disk
DISK_SEGMENTS = 256


def unit(v) -> np.ndarray:
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v)


def tangent_frame(n) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents t1, t2 with t1 × t2 = n (Duff et al. 2017, "Building an orthonormal basis, revisited")."""
    n = unit(n)
    s = math.copysign(1.0, n[2])
    a = -1.0 / (s + n[2])
    b = n[0] * n[1] * a
    t1 = np.array([1.0 + s * n[0] * n[0] * a, s * b, -s * n[0]])
    t2 = np.array([b, s + n[1] * n[1] * a, -n[1]])
    return t1, t2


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


def sphere_mesh(sh, em, subdivisions: int, segments: int) -> Shape:
    v, f = icosphere(sh.center, sh.radius, sh.orientation == "inward", subdivisions)
    return Shape("sphere", v, f, sh.material, em, {"center": np.asarray(sh.center, float), "radius": sh.radius,
                                                  "orientation": sh.orientation}, False)


def disk_mesh(sh, em, subdivisions: int, segments: int) -> Shape:
    v, f = disk_polygon(sh.center, sh.normal, sh.radius, segments)
    return Shape("disk", v, f, sh.material, em, {"center": np.asarray(sh.center, float),
                                                "normal": unit(sh.normal), "radius": sh.radius}, False)


def rectangle_mesh(sh, em, subdivisions: int, segments: int) -> Shape:
    c, u, w = (np.asarray(x, np.float64) for x in (sh.corner, sh.edge_u, sh.edge_v))
    v = np.array([c, c + u, c + u + w, c + w])
    return Shape("rectangle", v, np.array([[0, 1, 2], [0, 2, 3]]), sh.material, em,
                 {"corner": c, "edge_u": u, "edge_v": w}, True)


def mesh_mesh(sh, em, subdivisions: int, segments: int) -> Shape:
    tri = sh.triangles().reshape(-1, 3)
    return Shape("mesh", tri, np.arange(len(tri)).reshape(-1, 3), sh.material, em, {}, True)


# each shape kind of reference_renderer.shapes.KINDS as triangles (exact for the flat kinds)
MESHES = {"sphere": sphere_mesh, "disk": disk_mesh, "rectangle": rectangle_mesh, "mesh": mesh_mesh}


def inside_convex(sh: Shape, x) -> bool:
    """Is x strictly inside the convex mesh `sh` (every face plane has x on its inner side)?"""
    t = sh.triangles
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    inward = sh.analytic.get("orientation") == "inward"
    d = np.einsum("ij,ij->i", n, np.asarray(x, float) - t[:, 0])
    return bool(np.all(d > 0) if inward else np.all(d < 0))
