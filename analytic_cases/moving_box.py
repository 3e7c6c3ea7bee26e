r"""Moving box: an emitting rectangle moving across an orthographic view against a uniform background.

Scene: an orthographic camera at z = 3 looking down −z at a square window of side V (W × W pixels of side
h = V/W; its up vector is +x, so image rows run across the motion and the gate's tiles of consecutive pixels,
whole rows, resolve the profile along it), a constant environment L_env, and a rectangle [a, b] × [c, d] in the plane z = 0 (as written, its
object space) with normal +z, emitting L_box and reflecting nothing (Lambertian albedo 0) — a rectangle, or the same
as a mesh of two triangles (``shape``), which the tracer intersects through a BVH of its own in object space. Its motion has two
keys, at k0 (at rest) and k1 (translated by D along x and turned by θ about the z axis through the origin);
between them the translation is linear, s(t) = D (t − k0)/(k1 − k0). The shutter is [t0, t1].

Closed form. A camera ray meets either the box, whose radiance is L_box (albedo 0: nothing is reflected), or the
environment, so L(x, t) = L_env + (L_box − L_env) 1[x ∈ box(t)]. A pixel is a box filter in space and in time
(each sample has a uniform point of the pixel footprint P and a uniform time of the shutter), so its expectation
is

    I = L_env + (L_box − L_env) c̄,   c̄ = (1/(t1 − t0)) ∫_{t0}^{t1} |P ∩ box(t)| / h² dt,

the time average of the pixel's coverage. With θ = 0 the box and the footprint [x_j, x_j + h] × [y_i − h, y_i]
are axis-aligned and the motion runs along x, so the coverage factorises,
|P ∩ box(t)| = ℓ_y · ℓ_x(s(t)) with ℓ_y = |[y_i − h, y_i] ∩ [c, d]| and
ℓ_x(s) = max(0, min(x_j + h, b + s) − max(x_j, a + s)). On the part of the shutter inside [k0, k1] the change
of variable t → s turns the time average into the mean of ℓ_x over s uniform on [s(t0'), s(t1')]: ℓ_x(s) is the
trapezoid profile of the motion blur (0, rising with slope 1, flat at min(h, b − a), falling back to 0), a
piecewise-linear function of s with kinks at s = x_j − b, x_j − a, x_j + h − b, x_j + h − a. Its integral is
exact by the trapezoid rule on the pieces between kinks (exact for linear functions), in float64. Outside
[k0, k1] the box rests at the first or the last key, and those parts enter with their fractions of the shutter.
A zero-length shutter (t1 = t0) is the still image at s(t0); a motion that ends before the shutter opens
(k1 ≤ t0) has no blur: the still image of the last pose. A turn θ = ±90° at the last key (allowed only when the
shutter does not overlap the motion, where the coverage of a turning box has no such closed form) maps the box
to the axis-aligned [−d, −c] × [a, b] (θ = 90°) or [c, d] × [−b, −a] (θ = −90°), then shifted by D: its still
coverage again factorises. A wrong sense of rotation moves it to the other one.
"""

from __future__ import annotations

import numpy as np

from reference_renderer.errors import InputError
from reference_renderer.motion import Keyframe, Motion
from reference_renderer.scene import Camera, Emission, Environment, Integrator, Material, Mesh, Rectangle, Scene

from ._params import Param, resolve

NAME = "moving_box"
PARAMETERS = {
    "a": Param(-1.23, float, "box x-extent start a (object space; the view spans ±V/2)"),
    "b": Param(-0.61, float, "box x-extent end b > a"),
    "c": Param(-0.47, float, "box y-extent start c"),
    "d": Param(0.29, float, "box y-extent end d > c"),
    "D": Param(1.1, float, "translation along x between the keys"),
    "theta": Param(0.0, float, "turn about z at the last key, degrees: 0, 90 or -90"),
    "k0": Param(0.0, float, "time of the first key"),
    "k1": Param(1.0, float, "time of the last key (> k0)"),
    "t0": Param(0.0, float, "shutter open"),
    "t1": Param(1.0, float, "shutter close (>= t0)"),
    "L_env": Param(1.0, float, "background radiance", 0.0, None),
    "L_box": Param(3.0, float, "box radiance", 0.0, None),
    "view": Param(2.0, float, "view width V", 0.0, None, open_lo=True),
    "width": Param(32, int, "image width (= height)", 1, 4096),
    "shape": Param("rectangle", str, "the box as a rectangle or as a two-triangle mesh (its own BVH)",
                   choices=("rectangle", "mesh")),
}


def params(**o) -> dict:
    p = resolve(NAME, PARAMETERS, o)
    if not p["b"] > p["a"]:
        raise InputError("b", f"{p['b']} is not above a = {p['a']}", "give b > a")
    if not p["d"] > p["c"]:
        raise InputError("d", f"{p['d']} is not above c = {p['c']}", "give d > c")
    if not p["k1"] > p["k0"]:
        raise InputError("k1", f"{p['k1']} is not after k0 = {p['k0']}", "give k1 > k0")
    if p["t1"] < p["t0"]:
        raise InputError("t1", f"{p['t1']} is before t0 = {p['t0']}", "give t1 >= t0")
    if p["theta"] not in (0.0, 90.0, -90.0):
        raise InputError("theta", f"{p['theta']} has no closed form here", "give 0, 90 or -90")
    if p["theta"] != 0 and p["t1"] > p["k0"] and p["t0"] < p["k1"]:
        raise InputError("theta", "a turn during the shutter has no closed form here",
                         "let the shutter lie outside [k0, k1], or give theta=0")
    return p


def scene(**o) -> Scene:
    p = params(**o)
    V = p["view"]
    motion = Motion(keys=[Keyframe(p["k0"]), Keyframe(p["k1"], (p["D"], 0.0, 0.0), (0.0, 0.0, 1.0), p["theta"])])
    return Scene(name=NAME,
                 sensor=Camera(type="orthographic", position=(0, 0, 3), look_at=(0, 0, 0), up=(1, 0, 0),
                               view_width=V, width=p["width"], height=p["width"], shutter=(p["t0"], p["t1"])),
                 materials={"black": Material("lambert", albedo=0.0)},
                 shapes=[_box(p, motion)],
                 environment=Environment(p["L_env"]),
                 integrator=Integrator(max_depth=0, nee=False, rr="off")).validate()


def _box(p, motion):
    a, b, c, d = p["a"], p["b"], p["c"], p["d"]
    em = Emission(radiance=p["L_box"])
    if p["shape"] == "mesh":
        v = np.array([[a, c, 0.0], [b, c, 0.0], [b, d, 0.0], [a, d, 0.0]])
        return Mesh(vertices=v, faces=np.array([[0, 1, 2], [0, 2, 3]]), material="black", emission=em,
                    motion=motion)
    return Rectangle(corner=(a, c, 0.0), edge_u=(b - a, 0, 0), edge_v=(0, d - c, 0), material="black", emission=em,
                     motion=motion)


def overlap(lo, hi, a, b) -> float:
    """|[lo, hi] ∩ [a, b]|."""
    return max(0.0, min(hi, b) - max(lo, a))


def mean_overlap(lo, hi, a, b, s0, s1) -> float:
    """(1/(s1 − s0)) ∫_{s0}^{s1} |[lo, hi] ∩ [a + s, b + s]| ds, exact: the integrand is piecewise linear in s
    with kinks at lo − b, lo − a, hi − b, hi − a, so the trapezoid rule between kinks is exact."""
    if s1 == s0:
        return overlap(lo, hi, a + s0, b + s0)
    if s1 < s0:
        s0, s1 = s1, s0
    knots = sorted({s0, s1} | {k for k in (lo - b, lo - a, hi - b, hi - a) if s0 < k < s1})
    f = [overlap(lo, hi, a + s, b + s) for s in knots]
    area = sum(0.5 * (f[i] + f[i + 1]) * (knots[i + 1] - knots[i]) for i in range(len(knots) - 1))
    return area / (s1 - s0)


def _still_box(p, s: float, turned: bool):
    """The axis-aligned world box at translation s, turned by theta (the last pose) or not."""
    a, b, c, d = p["a"], p["b"], p["c"], p["d"]
    if turned and p["theta"] == 90.0:
        a, b, c, d = -d, -c, a, b
    elif turned and p["theta"] == -90.0:
        a, b, c, d = c, d, -b, -a
    return a + s, b + s, c, d


def coverage(**o) -> np.ndarray:
    """The time-averaged fraction of each pixel covered by the box, float64, as an image: with the camera's up
    vector +x and its right vector −y, image row i is the world strip x ∈ [V/2 − (i+1)h, V/2 − ih] and column j
    the strip y ∈ [V/2 − (j+1)h, V/2 − jh]."""
    p = params(**o)
    W, V = p["width"], p["view"]
    h = V / W
    xs = -V / 2 + h * np.arange(W)          # left pixel edges
    ys = V / 2 - h * np.arange(W)           # top pixel edges
    t0, t1, k0, k1, D = p["t0"], p["t1"], p["k0"], p["k1"], p["D"]
    s_of = lambda t: D * (min(max(t, k0), k1) - k0) / (k1 - k0)  # noqa: E731
    # pieces of the shutter: (weight, x-profile per column, box y-extent)
    pieces = []
    if t1 == t0:
        box = _still_box(p, s_of(t0), t0 >= k1)
        pieces.append((1.0, [overlap(x, x + h, box[0], box[1]) for x in xs], box[2:]))
    else:
        T = t1 - t0
        for lo, hi, turned in ((t0, min(t1, k0), False), (max(t0, k1), t1, True)):
            if hi > lo:
                box = _still_box(p, s_of(lo), turned)
                pieces.append(((hi - lo) / T, [overlap(x, x + h, box[0], box[1]) for x in xs], box[2:]))
        lo, hi = max(t0, k0), min(t1, k1)
        if hi > lo:
            a, b = p["a"], p["b"]
            prof = [mean_overlap(x, x + h, a, b, s_of(lo), s_of(hi)) for x in xs]
            pieces.append(((hi - lo) / T, prof, (p["c"], p["d"])))
    cov = np.zeros((W, W))
    for w, prof, (c, d) in pieces:
        ly = np.array([overlap(y - h, y, c, d) for y in ys])
        cov += w * np.outer(ly, np.asarray(prof)) / (h * h)
    return cov.T[::-1, :]  # cov[y strip from the top, x strip from the left] → image rows and columns


def expected(**o) -> np.ndarray:
    p = params(**o)
    v = p["L_env"] + (p["L_box"] - p["L_env"]) * coverage(**o)
    return np.repeat(v[:, :, None], 3, axis=2)
