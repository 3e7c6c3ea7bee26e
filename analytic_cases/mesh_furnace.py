r"""Mesh furnace: a convex triangle mesh (a bipyramid) of Lambertian albedo ρ in a constant environment, seen by an
orthographic camera — the still-mesh case that sees where the triangles' edges lie.

Scene: a bipyramid, the convex hull of a regular n-gon of circumradius 1 in the plane z = 0 (vertices
e_k = (cos 2πk/n, sin 2πk/n, 0)) and two apexes (0, 0, ±a), as a mesh of 2n triangles (T, e_k, e_{k+1}) and
(B, e_{k+1}, e_k), counter-clockwise seen from outside. It is turned by spin about its axis and then tipped by
tilt about the x axis (world = R_x(tilt) R_z(spin) · object), and seen from z = 3 looking down −z (right +x, up
+y) through a square window of side V, W × W pixels of side h = V/W, against a constant environment L_env.

Closed form. A convex solid cannot see itself: the hemisphere above any point of its surface lies in the
half-space above that face's plane, which holds no part of the solid. A camera ray that meets the solid
therefore returns the light of exactly one scattering, L_env times the directional albedo, ρ for a Lambertian
surface at every angle; a ray that misses returns L_env. Truncated at max_depth = 0 (the path stops at the
first hit, which emits nothing) the hit returns 0. A pixel is the mean radiance over its square footprint (box
filter), so with c the fraction of the pixel covered by the solid's projection,

    I = L_env [1 − (1 − ρ) c]   (max_depth ≠ 0),        I = L_env (1 − c)   (max_depth = 0).

The orthographic projection of a convex polyhedron is the convex hull of its projected vertices (the
projection of a convex hull is the convex hull of the projections), a convex polygon S. c is computed exactly in
float64: S is clipped to each pixel row y ∈ [y0, y1] (Sutherland–Hodgman against the two horizontal lines,
exact for a convex polygon), and the area of the clipped piece Q left of x is F(x) = ∫_{−∞}^x ℓ(t) dt with
ℓ(t) the length of Q's vertical chord at t — linear between consecutive vertex abscissae of Q (Q is convex), so
F is exact by the trapezoid rule on those pieces; the pixel's share is F(x1) − F(x0). Roulette and NEE do not change
the expectation.

What it sees. Each triangle p = v0 + u(v1 − v0) + v(v2 − v0) is bounded by three lines: v = 0 (edge v0v1),
u = 0 (edge v0v2) and u + v = 1 (edge v1v2). Inside the solid's outline, a triangle made slightly larger
overlaps its neighbour from outside and changes nothing seen (its flap faces the open half-space and returns
ρ L_env too, to first order); a smaller or shifted one opens cracks through which the camera sees the inside of
the solid, which is dark (a nearly closed cavity of albedo ρ < 1), not ρ L_env. On the outline, a larger
triangle pokes past the silhouette: more coverage. So the n equator edges, the outline when the tilt is small,
must be edges of every kind: face k's vertex list starts at the vertex that makes the equator its edge
u + v = 1 (k ≡ 0 mod 3), v = 0 (k ≡ 1) or u = 0 (k ≡ 2) for the upper faces, and k + 1 for the lower ones,
so every equator edge has two different kinds on its two faces and every kind lies on the outline. The outline
crosses the pixels obliquely for any spin that is not a multiple of 180°/n.
Source: the single-scattering argument of the convex furnace (convex_furnace.py); the polygon clipping of
Sutherland & Hodgman, "Reentrant polygon clipping", CACM 17(1), 1974.
"""

from __future__ import annotations

import numpy as np

from reference_renderer.errors import InputError
from reference_renderer.scene import Camera, Environment, Integrator, Material, Mesh, Scene

from ._params import Param, resolve

NAME = "mesh_furnace"
PARAMETERS = {
    "rho": Param(0.5, float, "Lambertian albedo ρ", 0.0, 1.0),
    "L_env": Param(1.0, float, "environment radiance", 0.0, None),
    "sides": Param(6, int, "sides n of the bipyramid's equator polygon", 3, 64),
    "apex": Param(0.6, float, "apex height a (the equator's circumradius is 1)", 0.0, 2.0, open_lo=True),
    "tilt": Param(21.0, float, "tip of the axis away from the view direction, degrees", 0.0, 90.0),
    "spin": Param(7.3, float, "turn about the axis before the tilt, degrees", -180.0, 180.0),
    "view": Param(2.5, float, "view width V (the solid spans about 2; wider views leave it a few pixels)", 0.0, 10.0, open_lo=True),
    "nee": Param(False, bool, "next-event estimation with MIS"),
    "max_depth": Param(-1, int, "scattering events, -1 = unbounded (needs rr)", -1, 100000),
    "rr": Param("throughput", str, "Russian roulette", choices=("off", "throughput")),
    "width": Param(64, int, "image width (= height)", 1, 1024),
}


def params(**o) -> dict:
    p = resolve(NAME, PARAMETERS, o)
    if p["max_depth"] < 0 and p["rr"] == "off":
        raise InputError("max_depth", "unbounded paths without Russian roulette never end",
                         "give max_depth >= 0 or rr=throughput")
    return p


def _rotation(tilt: float, spin: float) -> np.ndarray:
    t, s = np.radians(tilt), np.radians(spin)
    rx = np.array([[1, 0, 0], [0, np.cos(t), -np.sin(t)], [0, np.sin(t), np.cos(t)]])
    rz = np.array([[np.cos(s), -np.sin(s), 0], [np.sin(s), np.cos(s), 0], [0, 0, 1]])
    return rx @ rz


def mesh_arrays(**o) -> tuple[np.ndarray, np.ndarray]:
    """World vertices (n + 2, 3) and faces (2n, 3) of the bipyramid: equator 0..n−1, top apex n, bottom n + 1.
    Each face's list is rotated so that the equator edge is its edge u + v = 1, v = 0 or u = 0 in turn."""
    p = params(**o)
    n = p["sides"]
    phi = 2 * np.pi * np.arange(n) / n
    v = np.zeros((n + 2, 3))
    v[:n, 0], v[:n, 1] = np.cos(phi), np.sin(phi)
    v[n, 2], v[n + 1, 2] = p["apex"], -p["apex"]
    faces = []
    for k in range(n):
        top = [n, k, (k + 1) % n]           # (T, e_k, e_{k+1}): u + v = 1 is the equator edge
        bot = [n + 1, (k + 1) % n, k]
        # rotating a triangle's list by r keeps its winding and moves the equator edge to v1v2, v0v1, v0v2
        faces.append(top[k % 3:] + top[:k % 3])
        r = (k + 1) % 3
        faces.append(bot[r:] + bot[:r])
    return v @ _rotation(p["tilt"], p["spin"]).T, np.array(faces)


def scene(**o) -> Scene:
    p = params(**o)
    v, f = mesh_arrays(**o)
    return Scene(name=NAME,
                 sensor=Camera(type="orthographic", position=(0, 0, 3), look_at=(0, 0, 0), up=(0, 1, 0),
                               view_width=p["view"], width=p["width"], height=p["width"]),
                 materials={"m": Material("lambert", albedo=p["rho"])},
                 shapes=[Mesh(vertices=v, faces=f, material="m")],
                 environment=Environment(p["L_env"]),
                 integrator=Integrator(max_depth=p["max_depth"], nee=p["nee"], rr=p["rr"])).validate()


def convex_hull(pts: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull of 2-D points (Andrew's monotone chain), collinear points dropped."""
    pts = sorted(set(map(tuple, np.asarray(pts, np.float64))))
    if len(pts) < 3:
        return np.array(pts)

    def half(seq):
        out = []
        for q in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (q[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (q[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(q)
        return out[:-1]

    return np.array(half(pts) + half(pts[::-1]))


def silhouette(**o) -> np.ndarray:
    """The projection of the solid onto the image plane (x right, y up): a convex polygon, counter-clockwise."""
    v, _ = mesh_arrays(**o)
    return convex_hull(v[:, :2])


def shoelace(poly: np.ndarray) -> float:
    if len(poly) < 3:
        return 0.0
    x, y = poly[:, 0], poly[:, 1]
    return float(0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def clip_halfplane(poly: np.ndarray, a: float, b: float, c: float) -> np.ndarray:
    """Sutherland–Hodgman: the part of a convex polygon where a x + b y ≤ c."""
    out = []
    m = len(poly)
    for i in range(m):
        p, q = poly[i], poly[(i + 1) % m]
        sp, sq = a * p[0] + b * p[1] - c, a * q[0] + b * q[1] - c
        if sp <= 0:
            out.append(p)
        if (sp < 0 < sq) or (sq < 0 < sp):
            out.append(p + (q - p) * (sp / (sp - sq)))
    return np.array(out).reshape(-1, 2)


def _area_left(q: np.ndarray, xs: np.ndarray) -> np.ndarray:
    """Area of the convex polygon q left of each x in xs: the integral of its vertical chord length, which is
    linear between consecutive vertex abscissae, so the trapezoid rule on those pieces is exact."""
    if len(q) < 3:
        return np.zeros_like(xs)
    kx = np.unique(q[:, 0])
    a, b = q, np.roll(q, -1, axis=0)
    lo, hi = np.minimum(a[:, 0], b[:, 0]), np.maximum(a[:, 0], b[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.where(hi > lo, (b[:, 1] - a[:, 1]) / (b[:, 0] - a[:, 0]), 0.0)
    X = kx[:, None]
    on = (lo <= X) & (X <= hi)
    y = np.where(hi > lo, a[:, 1] + (X - a[:, 0]) * slope, a[:, 1])
    y2 = np.where(hi > lo, y, b[:, 1])   # a vertical edge spans both its ends
    top = np.max(np.where(on, np.maximum(y, y2), -np.inf), axis=1)
    bot = np.min(np.where(on, np.minimum(y, y2), np.inf), axis=1)
    chord = top - bot
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (chord[1:] + chord[:-1]) * np.diff(kx))])
    x = np.clip(xs, kx[0], kx[-1])
    k = np.clip(np.searchsorted(kx, x, side="right") - 1, 0, len(kx) - 1)
    cx = np.interp(x, kx, chord)
    return cum[k] + (x - kx[k]) * 0.5 * (chord[k] + cx)


def polygon_coverage(poly: np.ndarray, width: int, view: float) -> np.ndarray:
    """Exact fraction of each pixel of a W × W image of the square window [−V/2, V/2]² covered by a convex
    polygon (x right, y up): row i is y ∈ [V/2 − (i+1)h, V/2 − ih], column j is
    x ∈ [−V/2 + jh, −V/2 + (j+1)h]."""
    h = view / width
    xe = -view / 2 + h * np.arange(width + 1)
    cov = np.zeros((width, width))
    ylo, yhi = poly[:, 1].min(), poly[:, 1].max()
    for i in range(width):
        y1, y0 = view / 2 - h * i, view / 2 - h * (i + 1)
        if y0 >= yhi or y1 <= ylo:
            continue
        q = clip_halfplane(clip_halfplane(poly, 0.0, 1.0, y1), 0.0, -1.0, -y0)
        cov[i] = np.diff(_area_left(q, xe)) / (h * h)
    return np.clip(cov, 0.0, 1.0)


def projected_coverage(vertices, view) -> np.ndarray:
    """The exact covered fraction of each pixel of a square orthographic `view` (``origin``, ``right``, ``up``,
    ``width``, ``view_width``: fredholm/adapters/scene_export.View) by the projection of a convex mesh's
    `vertices`: the convex hull of the projected vertices, clipped per pixel row (polygon_coverage)."""
    from .case import NoClosedForm

    if view.kind != "orthographic" or view.width != view.height:
        raise NoClosedForm("projected coverage needs a square orthographic view")
    rel = np.asarray(vertices, np.float64) - view.origin
    pts = np.column_stack([rel @ view.right, rel @ view.up])
    return polygon_coverage(convex_hull(pts), view.width, view.view_width)


def coverage(**o) -> np.ndarray:
    p = params(**o)
    return polygon_coverage(silhouette(**o), p["width"], p["view"])


def expected(**o) -> np.ndarray:
    p = params(**o)
    c = coverage(**o)
    hit = 0.0 if p["max_depth"] == 0 else p["rho"]
    v = p["L_env"] * (1 - (1 - hit) * c)
    return np.repeat(v[:, :, None], 3, axis=2)
