"""The triangle mesh: from ``file`` (OBJ, PLY, … through trimesh) or given ``vertices`` and ``faces``.

Face normals follow the winding (counter-clockwise seen from the front); ``flip_normals`` reverses them.
``scale`` and ``translate`` are applied to the vertices, in that order.

Device records: every triangle is layout.TRI_STRIDE reals (v0, e1, e2) in BVH order with its material and
emitter; the still meshes share one BVH (the root, node 0); each moving mesh has a BVH of its own over its
object-space triangles, appended after it (its root and triangle range go to the time tables, motion.py and
kernels/motion_mesh.cl). An emitting mesh is one emitter whose NEE picks a triangle by area (its CDF) and a
point uniformly on it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import bvh, fields, layout
from ..errors import InputError
from ..motion import Motion
from .base import Emission, PackContext, Shape, Vec3, prim_id


@dataclass
class Mesh(Shape):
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
    motion: Motion | None = None  # a BVH of its own in object space (kernels/motion_mesh.cl)

    kind = "mesh"
    keys = ("file", "vertices", "faces", "scale", "translate", "flip_normals")

    def triangles(self) -> np.ndarray:
        """(n, 3, 3) float64 corner positions after the transform and the optional flip."""
        v = np.asarray(self.vertices, dtype=np.float64) * self.scale + np.asarray(self.translate)
        f = np.asarray(self.faces, dtype=np.int64)
        if self.flip_normals:
            f = f[:, ::-1]
        return v[f]

    # --- JSON and model ------------------------------------------------------------------------------------
    @classmethod
    def from_json(cls, d, path, material, emission, base_dir):
        mesh = cls(file=d.get("file"), vertices=None, faces=None, scale=d.get("scale", 1.0),
                   translate=d.get("translate", (0, 0, 0)), flip_normals=d.get("flip_normals", False),
                   material=material, emission=emission)
        if "vertices" in d or "faces" in d:
            try:
                mesh.vertices = np.asarray(d.get("vertices"), dtype=np.float64)
                mesh.faces = np.asarray(d.get("faces"), dtype=np.int64)
            except (TypeError, ValueError):
                raise InputError(f"{path}.vertices", "expected lists of numbers", "check the inline mesh")
        mesh.load(path, base_dir)
        return mesh

    def own_json(self) -> dict:
        d: dict = {}
        if self.file is not None:
            d["file"] = self.file
        else:
            d["vertices"] = np.asarray(self.vertices).tolist()
            d["faces"] = np.asarray(self.faces).tolist()
        d.update(scale=self.scale, translate=list(self.translate), flip_normals=self.flip_normals)
        return d

    def load(self, path: str, base_dir: Path | None = None) -> None:
        """Read ``file`` (relative to ``base_dir``) unless the vertices are given, and check the arrays."""
        if self.vertices is None:
            if not self.file:
                raise InputError(f"{path}.file", "a mesh needs a file or vertices and faces",
                                 "give \"file\": \"x.obj\"")
            fpath = Path(self.file)
            if not fpath.is_absolute() and base_dir is not None:
                fpath = base_dir / fpath
            if not fpath.is_file():
                raise InputError(f"{path}.file", f"mesh file {str(fpath)!r} not found",
                                 "give a path to an existing OBJ/PLY file, relative to the scene file")
            import trimesh   # optional at import time: only mesh files need it

            try:
                tm = trimesh.load(str(fpath), force="mesh", process=False)
            except Exception as exc:  # trimesh raises many kinds
                raise InputError(f"{path}.file", f"cannot read {fpath.name}: {exc}", "give a valid OBJ/PLY mesh")
            self.vertices, self.faces = np.asarray(tm.vertices, np.float64), np.asarray(tm.faces, np.int64)
            self.file = str(fpath)
        v = np.asarray(self.vertices, dtype=np.float64)
        f = np.asarray(self.faces)
        if v.ndim != 2 or v.shape[1] != 3 or not np.isfinite(v).all():
            raise InputError(f"{path}.vertices", "expected finite (n, 3) positions", "check the mesh")
        if f.ndim != 2 or f.shape[1] != 3 or len(f) == 0 or f.min() < 0 or f.max() >= len(v):
            raise InputError(f"{path}.faces", "expected (m, 3) vertex indices in range", "check the mesh")
        self.vertices, self.faces = v, f.astype(np.int64)
        self.scale = fields.positive(self.scale, f"{path}.scale")
        self.translate = fields.vec3(self.translate, f"{path}.translate")
        fields.boolean(self.flip_normals, f"{path}.flip_normals")

    def check(self, path, materials):
        self.load(path)

    def rescale(self, s):
        self.scale, self.translate = self.scale * s, tuple(s * c for c in self.translate)

    def limit_checks(self, path):
        v = np.asarray(self.vertices, np.float64) * self.scale
        out = [("coords", v + np.asarray(self.translate), f"{path}.vertices")]
        f = np.asarray(self.faces)
        e = np.linalg.norm(v[f[:, [1, 2, 0]]] - v[f], axis=2)
        e = e[e > 0]   # a degenerate (zero) edge is the mesh's own matter, not the precision's
        if e.size:
            out.append(("length", float(e.min()), f"{path}.vertices (shortest triangle edge)"))
        return out

    # --- device --------------------------------------------------------------------------------------------
    @classmethod
    def features(cls, shapes):
        return {"meshes": bool(shapes)}

    @classmethod
    def pack(cls, meshes: list, ctx: PackContext, out) -> None:
        """Triangles and BVH nodes (module docstring); out.moving_meshes gets (mesh index, root node, first
        triangle, triangle count) per moving mesh."""
        groups = [[mi for mi, m in enumerate(meshes) if m.motion is None]]
        groups += [[mi] for mi, m in enumerate(meshes) if m.motion is not None]
        if not groups[0]:
            groups = groups[1:]
        mesh_emitter = np.full(len(meshes), -1)
        tris_l, tinfo_l, boxes_l, info_l = [], [], [], []
        n_tri = n_node = 0
        for g in groups:
            tri_list = [meshes[mi].triangles() for mi in g]
            all_t = np.concatenate(tri_list)
            owner = np.concatenate([np.full(len(t), mi) for t, mi in zip(tri_list, g)])
            e1, e2 = all_t[:, 1] - all_t[:, 0], all_t[:, 2] - all_t[:, 0]
            areas = 0.5 * np.linalg.norm(np.cross(e1, e2), axis=1)
            order, boxes, info, depth = bvh.build(all_t)
            out.bvh_depth = max(out.bvh_depth, depth)
            inv = np.empty_like(order)
            inv[order] = np.arange(len(order)) + n_tri
            t_sorted = all_t[order]
            tris_l.append(np.concatenate([t_sorted[:, 0], t_sorted[:, 1] - t_sorted[:, 0],
                                          t_sorted[:, 2] - t_sorted[:, 0]], axis=1))
            for mi in g:
                m = meshes[mi]
                if m.emission is None:
                    continue
                sel = np.nonzero(owner == mi)[0]
                a = areas[sel]
                start = sum(len(x) for x in ctx.emit_tris)
                rec = np.concatenate([all_t[sel, 0], e1[sel], e2[sel], inv[sel][:, None].astype(np.float64)],
                                     axis=1)
                ctx.emit_tris.append(rec)
                cdf = np.cumsum(a) / a.sum()
                cdf[-1] = 1.0
                ctx.emit_cdf.append(cdf)
                mesh_emitter[mi] = ctx.add_emitter(m.emission, prim_id(layout.PRIM_TRI, start), float(a.sum()),
                                                   (0, 0, 0), len(sel))
            tinfo_l.append(np.stack([np.array([ctx.mat_index[meshes[o].material] for o in owner[order]]),
                                     mesh_emitter[owner[order]]], axis=1).astype(np.int32))
            info = np.array(info, np.int32).copy()
            info[:, 0] += np.where(info[:, 1] > 0, n_tri, n_node)   # leaves: first triangle; inner: first child
            boxes_l.append(boxes)
            info_l.append(info)
            if meshes[g[0]].motion is not None:
                out.moving_meshes.append((g[0], n_node, n_tri, len(all_t)))
            else:
                out.counts["n_nodes"] = len(boxes)  # the still BVH
            n_tri += len(all_t)
            n_node += len(boxes)
        out.counts.setdefault("n_nodes", 0)
        if groups:
            out.reals["tris"], out.ints["tri_info"] = np.concatenate(tris_l), np.concatenate(tinfo_l)
            out.reals["nodes"], out.ints["node_info"] = np.concatenate(boxes_l), np.concatenate(info_l)
            out.triangles = n_tri
        else:
            out.reals["tris"] = np.zeros((1, layout.TRI_STRIDE))
            out.ints["tri_info"] = np.zeros((1, 2), np.int32)
            out.reals["nodes"], out.ints["node_info"] = np.zeros((1, layout.NODE_STRIDE)), np.zeros((1, 2), np.int32)
