"""Intersection through the kernel (probe rays, emission only) against trimesh's ray queries and numpy."""

import numpy as np
import trimesh

from reference_renderer.render import render
from reference_renderer.scene import (Disk, Emission, Integrator, Material, Mesh, Probe, RadianceProbe, Rectangle,
                                      Scene, Sphere)


def _rays(n, seed):
    rng = np.random.default_rng(seed)
    o = rng.uniform(-2, 2, (n, 3))
    d = rng.normal(size=(n, 3))
    return o, d / np.linalg.norm(d, axis=1, keepdims=True)


def _probe_scene(shapes, o, d, materials=None):
    return Scene(sensor=Probe(rays=[RadianceProbe(tuple(a), tuple(b)) for a, b in zip(o, d)]), shapes=shapes,
                 materials=materials or {"black": Material("lambert", albedo=0.0)},
                 integrator=Integrator(max_depth=0, rr="off")).validate()


def test_mesh_hits_match_trimesh(dev):
    rng = np.random.default_rng(7)
    ico = trimesh.creation.icosphere(subdivisions=2, radius=1.2)
    v = ico.vertices * (1 + 0.25 * rng.random((len(ico.vertices), 1)))  # bumpy, non-convex
    tm = trimesh.Trimesh(v, ico.faces, process=False)
    box = trimesh.creation.box(extents=(0.5, 0.5, 0.5))
    box.apply_translation((0.2, -0.1, 0.1))
    both = trimesh.util.concatenate([tm, box])
    o, d = _rays(3000, 3)
    sc = _probe_scene([Mesh(vertices=np.asarray(both.vertices), faces=np.asarray(both.faces), material="black",
                            emission=Emission(radiance=1.0))], o, d)
    for prec in ("f32", "f64"):
        L = render(sc, 1, device=dev, precision=prec).moments.mean[0, :, 0]
        tri = both.ray.intersects_first(o, d)
        front = (tri >= 0) & (np.einsum("ij,ij->i", both.face_normals[np.maximum(tri, 0)], d) < 0)
        agree = (L > 0.5) == front
        assert agree.mean() > 0.998, (prec, agree.mean())
        assert front.sum() > 300 and (~front).sum() > 300


def _sphere_t(o, d, c, r):
    f = o - c
    b = np.einsum("ij,j->i", d, np.zeros(3)) + np.einsum("ij,ij->i", f, d)
    disc = b * b - (np.einsum("ij,ij->i", f, f) - r * r)
    s = np.sqrt(np.maximum(disc, 0))
    t0, t1 = -b - s, -b + s
    t = np.where(t0 > 0, t0, np.where(t1 > 0, t1, np.inf))
    return np.where(disc >= 0, t, np.inf)


def _plane_t(o, d, p0, n):
    dn = d @ n
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((p0 - o) @ n) / dn
    return np.where(t > 0, t, np.inf)


def test_analytic_shapes_closest_hit(dev):
    """A sphere (red), a disk (green) and a rectangle (blue), all emitting on both sides: the colour seen along
    each ray names the closest shape; numpy's closed-form intersections must agree."""
    c, r = np.array([0.3, 0.2, -0.1]), 0.7
    dc, dn, dr = np.array([-0.5, 0.4, 0.6]), np.array([0.3, 0.9, 0.2]) / np.linalg.norm([0.3, 0.9, 0.2]), 0.6
    rc, ru, rv = np.array([-1.0, -1.0, 0.5]), np.array([1.5, 0.2, 0.0]), np.array([0.3, 1.1, 0.4])
    o, d = _rays(3000, 11)
    sc = _probe_scene([
        Sphere(center=tuple(c), radius=r, material="black", emission=Emission((1, 0, 0), two_sided=True)),
        Disk(center=tuple(dc), normal=tuple(dn), radius=dr, material="black",
             emission=Emission((0, 1, 0), two_sided=True)),
        Rectangle(corner=tuple(rc), edge_u=tuple(ru), edge_v=tuple(rv), material="black",
                  emission=Emission((0, 0, 1), two_sided=True))], o, d)
    ts = _sphere_t(o, d, c, r)
    td = _plane_t(o, d, dc, dn)
    q = o + np.where(np.isfinite(td), td, 0)[:, None] * d - dc
    td = np.where(np.einsum("ij,ij->i", q, q) <= dr * dr, td, np.inf)
    nr = np.cross(ru, rv)
    tr = _plane_t(o, d, rc, nr / np.linalg.norm(nr))
    q = o + np.where(np.isfinite(tr), tr, 0)[:, None] * d - rc
    M = np.linalg.pinv(np.stack([ru, rv], 1))
    ab = q @ M.T
    tr = np.where((ab >= 0).all(1) & (ab <= 1).all(1), tr, np.inf)
    T = np.stack([ts, td, tr], 1)
    expect = np.where(np.isfinite(T).any(1), np.argmin(T, 1), -1)
    for prec in ("f32", "f64"):
        L = render(sc, 1, device=dev, precision=prec).moments.mean[0]
        seen = np.where(L.max(1) > 0.5, np.argmax(L, 1), -1)
        assert (seen == expect).mean() > 0.998, prec
        assert len(set(expect)) == 4
