"""Scene → flat device records (layouts in kernels/hit.cl, emitters.cl, bsdf.cl, camera.cl)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

import brdfs

from . import bvh
from .motion import pack_time
from .scene import Camera, Disk, Probe, Rectangle, Scene, Sphere

PRIM_SPHERE, PRIM_DISK, PRIM_RECT, PRIM_TRI = 0, 1, 2, 3
EMIT_AREA, EMIT_ENV = 0, 2
MAX_RECORDS = 1 << 24  # indices are stored as exact fp32 reals


def prim_id(kind: int, i: int) -> int:
    return (kind << 28) | i


@dataclass
class Packed:
    reals: dict[str, np.ndarray] = field(default_factory=dict)
    ints: dict[str, np.ndarray] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    offset_rel: float = 0.0
    bvh_depth: int = 0
    moving_meshes: list = field(default_factory=list)
    triangles: int = 0


def _unit(v):
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v)


def _surfaces_under(points, spheres, disks, rects, packed) -> tuple[np.ndarray, np.ndarray]:
    """For each irradiance probe point (N, 3): the primitive it sits on (kind, index), the first match in the
    order spheres, disks, rectangles, triangles, or (−1, 0) for a probe in free space. Rays leaving the probe then
    skip that primitive exactly, as rays leaving a hit do: no offset is needed."""
    x = np.asarray(points, np.float64).reshape(-1, 3)
    kind, index = np.full(len(x), -1, np.int64), np.zeros(len(x), np.int64)
    tol = 1e-6

    def claim(hit, k, i):
        new = hit & (kind < 0)
        kind[new], index[new] = k, i

    for i, sp in enumerate(spheres):
        claim(np.abs(np.linalg.norm(x - sp.center, axis=1) - sp.radius) <= tol * sp.radius, PRIM_SPHERE, i)
    for i, d in enumerate(disks):
        n = _unit(d.normal)
        q = x - d.center
        h = q @ n
        claim((np.abs(h) <= tol * d.radius) & (np.linalg.norm(q - h[:, None] * n, axis=1) <= d.radius * (1 + tol)),
              PRIM_DISK, i)
    for i, r in enumerate(rects):
        u, v = np.asarray(r.edge_u, np.float64), np.asarray(r.edge_v, np.float64)
        c = np.cross(u, v)
        n = c / np.linalg.norm(c)
        q = x - r.corner
        h = q @ n
        size = max(np.linalg.norm(u), np.linalg.norm(v))
        ab = np.linalg.lstsq(np.stack([u, v], 1), (q - h[:, None] * n).T, rcond=None)[0].T   # (N, 2)
        claim((np.abs(h) <= tol * size) & (ab >= -tol).all(1) & (ab <= 1 + tol).all(1), PRIM_RECT, i)
    if packed.triangles:
        tr = np.asarray(packed.reals.get("tris"), np.float64).reshape(-1, 9)
        v0, e1, e2 = tr[:, 0:3], tr[:, 3:6], tr[:, 6:9]
        nrm = np.cross(e1, e2)
        ln = np.maximum(np.linalg.norm(nrm, axis=1), 1e-300)
        size = np.maximum(np.linalg.norm(e1, axis=1), np.linalg.norm(e2, axis=1))
        for j in np.nonzero(kind < 0)[0]:   # few probes reach here; each is tested against every triangle
            dist = np.abs(np.einsum("ij,ij->i", x[j] - v0, nrm)) / ln
            for k in np.nonzero(dist <= tol * size)[0]:
                ab = np.linalg.lstsq(np.stack([e1[k], e2[k]], 1), x[j] - v0[k], rcond=None)[0]
                if ab.min() >= -tol and ab.sum() <= 1 + tol:
                    kind[j], index[j] = PRIM_TRI, int(k)
                    break
    return kind, index


def _spectral_packer(scene: Scene):
    """(colour value → what the record holds, spectra table). RGB film: a spectrum becomes linear sRGB
    (spectra.reflectance_to_rgb / radiance_to_rgb). Spectral film: every colour value becomes a spectrum of
    the table (a grey value a constant one), and the record holds its offset in the first slot."""
    from . import spectra

    if not scene.spectral:
        def rgb(v, reflectance: bool):
            if isinstance(v, spectra.Spectrum):
                return tuple((spectra.reflectance_to_rgb if reflectance else spectra.radiance_to_rgb)(v))
            return tuple(v)
        return rgb, None
    table: list = []

    def offset(v, reflectance: bool):
        s = v if isinstance(v, spectra.Spectrum) else spectra.constant(v[0])
        table.append(s)
        return (float(len(table) - 1), 0.0, 0.0)
    return offset, table


def pack(scene: Scene, precision: str) -> Packed:
    dt = np.float64 if precision == "f64" else np.float32
    colour_of, spectra_list = _spectral_packer(scene)
    mat_index = {k: i for i, k in enumerate(scene.materials)}
    emit_rec: list[np.ndarray] = []
    emit_info: list[list[int]] = []
    emit_tris: list[np.ndarray] = []
    emit_cdf: list[np.ndarray] = []
    emit_mod: list = []  # each emitter's L_e(t) modulation, or None (motion.py)

    def add_emitter(em, prim: int, area: float, center=(0, 0, 0), count: int = 0) -> int:
        r = np.zeros(16)
        r[0:3] = colour_of(em.radiance, False)
        r[3:6] = em.axis
        r[6] = em.cos_theta
        r[7] = area
        r[8:11] = center
        r[12] = 1.0 if em.two_sided else 0.0
        emit_rec.append(r)
        emit_info.append([EMIT_AREA, prim, 1 if em.profile == "cap" else 0, count])
        emit_mod.append(em.modulation)
        return len(emit_rec) - 1

    spheres, disks, rects, meshes = [], [], [], []
    for sh in scene.shapes:
        (spheres if isinstance(sh, Sphere) else disks if isinstance(sh, Disk) else
         rects if isinstance(sh, Rectangle) else meshes).append(sh)

    sph = np.zeros((max(len(spheres), 1), 12))
    for i, s in enumerate(spheres):
        e = -1
        if s.emission is not None:
            a = 4 * np.pi * s.radius ** 2
            if s.emission.profile == "cap":
                a = 2 * np.pi * s.radius ** 2 * (1 - s.emission.cos_theta)
            e = add_emitter(s.emission, prim_id(PRIM_SPHERE, i), a, s.center)
        cap = mat_index[s.cap_material] if s.cap_material is not None else -1
        sph[i] = [*s.center, s.radius, -1.0 if s.orientation == "inward" else 1.0, mat_index[s.material], e, cap,
                  *s.cap_axis, s.cap_cos]
    dsk = np.zeros((max(len(disks), 1), 12))
    for i, d in enumerate(disks):
        a = np.pi * d.radius ** 2
        e = add_emitter(d.emission, prim_id(PRIM_DISK, i), a, d.center) if d.emission else -1
        dsk[i] = [*d.center, *_unit(d.normal), d.radius, mat_index[d.material], e, a, 0, 0]
    rct = np.zeros((max(len(rects), 1), 24))
    for i, r in enumerate(rects):
        u, v = np.asarray(r.edge_u, np.float64), np.asarray(r.edge_v, np.float64)
        c = np.cross(u, v)
        a = float(np.linalg.norm(c))
        n = c / a
        vn, nu = np.cross(v, n), np.cross(n, u)
        ud, vd = vn / np.dot(u, vn), nu / np.dot(v, nu)
        e = add_emitter(r.emission, prim_id(PRIM_RECT, i), a, r.corner) if r.emission else -1
        rct[i, :21] = [*r.corner, *u, *v, *n, *ud, *vd, a, mat_index[r.material], e]

    # Triangle meshes: the still ones in one BVH (the root, node 0); each moving mesh in a BVH of its own over its
    # object-space triangles, appended after it (its root and triangle range go to the time tables, motion.py).
    out = Packed()
    groups = [[mi for mi, m in enumerate(meshes) if m.motion is None]]
    groups += [[mi] for mi, m in enumerate(meshes) if m.motion is not None]
    if not groups[0]:
        groups = groups[1:]
    mesh_emitter = np.full(len(meshes), -1)
    tris_l, tinfo_l, boxes_l, info_l = [], [], [], []
    # out.moving_meshes: (mesh index, root node, first triangle, triangle count) per moving mesh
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
            start = sum(len(x) for x in emit_tris)
            rec = np.concatenate([all_t[sel, 0], e1[sel], e2[sel], inv[sel][:, None].astype(np.float64)], axis=1)
            emit_tris.append(rec)
            cdf = np.cumsum(a) / a.sum()
            cdf[-1] = 1.0
            emit_cdf.append(cdf)
            mesh_emitter[mi] = add_emitter(m.emission, prim_id(PRIM_TRI, start), float(a.sum()), (0, 0, 0),
                                           len(sel))
        tinfo_l.append(np.stack([np.array([mat_index[meshes[o].material] for o in owner[order]]),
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
        out.reals["tris"], out.ints["tri_info"] = np.zeros((1, 9)), np.zeros((1, 2), np.int32)
        out.reals["nodes"], out.ints["node_info"] = np.zeros((1, 6)), np.zeros((1, 2), np.int32)

    env_index = -1
    if scene.environment is not None:
        r = np.zeros(16)
        r[0:3] = colour_of(scene.environment.radiance, False)
        r[7] = 4 * np.pi
        emit_rec.append(r)
        emit_info.append([EMIT_ENV, -1, 0, 0])
        emit_mod.append(None)
        env_index = len(emit_rec) - 1
    pts = np.zeros((max(len(scene.point_lights), 1), 6))
    for i, p in enumerate(scene.point_lights):
        pts[i] = [*p.position, *colour_of(p.intensity, False)]

    mats = np.zeros((len(scene.materials), brdfs.MATERIAL_STRIDE))
    for i, (k, m) in enumerate(scene.materials.items()):
        model = brdfs.get(m.type)
        params = model.pack(m)
        mats[i, 0] = model.type_id
        mats[i, 1:4] = colour_of(m.albedo, True)
        mats[i, 4:4 + len(params)] = params

    for name, n in (("spheres", len(spheres)), ("disks", len(disks)), ("rects", len(rects)),
                    ("emitters", len(emit_rec)), ("triangles", out.triangles)):
        if n >= MAX_RECORDS:
            raise ValueError(f"too many {name}: {n}")

    # Sensor
    s = scene.sensor
    if isinstance(s, Camera):
        cam = np.zeros(20)
        pos = np.asarray(s.position, np.float64)
        fwd = _unit(np.subtract(s.look_at, pos))
        right = _unit(np.cross(fwd, s.up))
        up = np.cross(right, fwd)
        aspect = s.width / s.height
        if s.type == "perspective":
            hy = np.tan(np.radians(s.fov) / 2)
            hx = hy * aspect
        else:
            hx = s.view_width / 2
            hy = hx / aspect
        cam[0] = 0 if s.type == "perspective" else 1
        cam[1:4], cam[4:7], cam[7:10], cam[10:13], cam[13], cam[14] = pos, fwd, right, up, hx, hy
        cam[15], cam[16] = 2 * hx / s.width, 2 * hy / s.height
        sensor = cam
    else:
        assert isinstance(s, Probe)
        sensor = np.zeros((s.count, 8))
        for i, r in enumerate(s.rays):
            sensor[i] = [0, *r.origin, *_unit(r.direction), 0]
        if s.irradiance:
            at = np.array([q.point for q in s.irradiance], np.float64)
            up = np.array([q.normal for q in s.irradiance], np.float64)
            kind, index = _surfaces_under(at, spheres, disks, rects, out)
            sensor[len(s.rays):] = np.column_stack([np.where(kind >= 0, 2 + kind, 1), at,
                                                    up / np.linalg.norm(up, axis=1, keepdims=True), index])

    eps = np.finfo(dt).eps
    out.offset_rel = float(64 * eps)

    def f(a):
        return np.ascontiguousarray(np.asarray(a, np.float64).ravel(), dtype=dt)

    out.reals.update(spheres=f(sph), disks=f(dsk), rects=f(rct), points=f(pts), materials=f(mats),
                     sensor=f(sensor))
    out.reals["tris"], out.reals["nodes"] = f(out.reals["tris"]), f(out.reals["nodes"])
    out.reals["emitters"] = f(np.array(emit_rec) if emit_rec else np.zeros((1, 16)))
    out.ints["emitter_info"] = np.ascontiguousarray(
        np.array(emit_info, np.int32) if emit_info else np.zeros((1, 4), np.int32)).ravel()
    out.reals["emit_tris"] = f(np.concatenate(emit_tris) if emit_tris else np.zeros((1, 10)))
    out.reals["emit_cdf"] = f(np.concatenate(emit_cdf) if emit_cdf else np.zeros(1))
    out.ints["tri_info"] = np.ascontiguousarray(out.ints["tri_info"], np.int32).ravel()
    out.ints["node_info"] = np.ascontiguousarray(out.ints["node_info"], np.int32).ravel()
    if spectra_list is not None:   # the spectra (kernels/spectrum.cl) and the film's CMFs (kernels/film.cl)
        from . import spectra

        table, offs = spectra.pack_table(spectra_list)
        albedo = [spectra_list[int(k)] for k in mats[:, 1]]   # the materials' albedo spectra, for the pdf below
        for arr in (mats[:, 1], ):
            arr[:] = [offs[int(k)] for k in arr]
        out.reals["spectra"] = f(table)
        out.reals["cmf"] = f(spectra.pack_cmf())
        out.reals["materials"] = f(mats)
        er = np.array(emit_rec) if emit_rec else np.zeros((1, 16))
        # the wavelength pdf follows the emitted spectra (area emitters, the environment, point lights) and the
        # materials' albedos (spectra.wavelength_cdf)
        emitted = [spectra_list[int(k)] for k in (er[:, 0] if emit_rec else [])]
        emitted += [spectra_list[int(k)] for k in pts[: len(scene.point_lights), 3]]
        grid = 2.0 ** -24 if precision == "f32" else 2.0 ** -32   # the resolution of the random numbers (rng.cl)
        out.reals["lambda_cdf"] = f(spectra.wavelength_cdf(emitted, grid=grid, albedo=albedo,
                                                                  max_depth=scene.integrator.max_depth))
        if emit_rec:
            er[:, 0] = [offs[int(k)] for k in er[:, 0]]
        out.reals["emitters"] = f(er)
        pts[: len(scene.point_lights), 3] = [offs[int(k)] for k in pts[: len(scene.point_lights), 3]]
        out.reals["points"] = f(pts)
    shutter = scene.sensor.shutter if isinstance(s, Camera) else (0.0, 0.0)
    tdata, tmap = pack_time(shutter, [[x.motion for x in kind] for kind in (spheres, disks, rects)],
                            [(meshes[mi].motion, root, first, n) for mi, root, first, n in out.moving_meshes],
                            emit_mod)
    out.reals["tdata"], out.ints["tmap"] = f(tdata), tmap
    out.counts.update(n_spheres=len(spheres), n_disks=len(disks), n_rects=len(rects), n_emitters=len(emit_rec),
                      env_emitter=env_index, n_points=len(scene.point_lights))
    return out
