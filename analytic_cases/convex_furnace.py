r"""Convex furnace: a Lambertian sphere in a constant environment, seen by an orthographic camera.

Scene: a sphere of radius R and albedo ρ at the origin, a constant environment L_env, an orthographic camera
looking down −z with a square view of width W > 2R.

Closed form. A convex object cannot see itself, so the light leaving it has scattered exactly once: at a point
with cosine μ to the view direction the radiance is a(μ) L_env with a the directional albedo — for a Lambertian
surface a(μ) = ρ for every μ. A pixel is the mean over its square footprint (the box filter), so its expected
value is L_env [1 − (1 − ρ) c] with c the fraction of the pixel covered by the sphere's silhouette, the disk of
radius R. The coverage is computed exactly from the area of a disk–rectangle intersection,
∫ (clip of √(R² − x²)) dx in closed form, in float64. With ρ = 1 the sphere is invisible.

Truncated depth. ``max_depth`` = k counts scattering events. The one bounce that light leaving the sphere has
taken is a scattering event, so for every k ≥ 1 (and k = −1) the pixel is L_env [1 − (1 − ρ) c]. At k = 0 the
path ends at the sphere, which does not emit: the sphere is black and a pixel sees only the environment around
its silhouette, L_env (1 − c).

Tessellated (an outside renderer sent the inscribed icosphere, fredholm/adapters/tessellate.py). The argument
(a convex solid cannot see itself) holds for the convex polyhedron too, but c is then the coverage of the
polyhedron's projection, the convex hull of its projected vertices, which lies inside the disk: `tessellated`
computes c exactly for the mesh sent (mesh_furnace.projected_coverage), never the sphere's.
(Other BSDFs of brdfs/ follow when their albedo closed forms or quadratures are wired in.)
"""

from __future__ import annotations

import numpy as np

from reference_renderer.scene import Camera, Environment, Integrator, Material, Scene, Sphere

from ._params import Param, resolve

NAME = "convex_furnace"
PARAMETERS = {
    "rho": Param(0.6, float, "Lambertian albedo ρ", 0.0, 1.0),
    "L_env": Param(1.5, float, "environment radiance", 0.0, None),
    "radius": Param(1.0, float, "sphere radius R", 0.0, None, open_lo=True),
    "view": Param(2.5, float, "view width in units of R (> 2)", 2.0, None, open_lo=True),
    "nee": Param(True, bool, "next-event estimation with MIS"),
    "max_depth": Param(-1, int, "scattering events, -1 = unbounded", -1, 100000),
    "width": Param(32, int, "image width (= height)", 1, 4096),
}
TESSELLATION = ("convex furnace: L_env [1 - (1 - rho) c] with c the exact coverage of the icosphere's projection "
                "(the convex hull of its projected vertices), not the disk's")
COMPARE_BASE = {"width": 32}
COMPARE_ROWS = ({},)


def params(**o) -> dict:
    return resolve(NAME, PARAMETERS, o)


def scene(**o) -> Scene:
    p = params(**o)
    R = p["radius"]
    return Scene(name=NAME,
                 sensor=Camera(type="orthographic", position=(0, 0, 3 * R), look_at=(0, 0, 0), up=(0, 1, 0),
                               view_width=p["view"] * R, width=p["width"], height=p["width"]),
                 materials={"m": Material("lambert", albedo=p["rho"])}, shapes=[Sphere(radius=R, material="m")],
                 environment=Environment(p["L_env"]),
                 integrator=Integrator(max_depth=p["max_depth"], nee=p["nee"])).validate()


def _prim(x, R):
    """∫₀^x √(R² − t²) dt for |x| ≤ R."""
    x = np.clip(x, -R, R)
    return 0.5 * (x * np.sqrt(np.maximum(R * R - x * x, 0)) + R * R * np.arcsin(x / R))


def rect_disk_area(x0, x1, y0, y1, R) -> float:
    """Exact area of the disk of radius R (centred at 0) inside [x0, x1] × [y0, y1]:
    ∫ max(0, min(y1, s) − max(y0, −s)) dx with s(x) = √(R² − x²). The interval is split where s = |y0| or
    |y1|; on each piece the integrand is one of y1 − y0, s − y0, y1 + s, 2s (or 0), integrated in closed form."""
    lo, hi = max(x0, -R), min(x1, R)
    if hi <= lo:
        return 0.0
    cuts = {lo, hi}
    for y in (y0, y1):
        if abs(y) < R:
            xc = np.sqrt(R * R - y * y)
            cuts |= {c for c in (-xc, xc) if lo < c < hi}
    cuts = sorted(cuts)
    area = 0.0
    for a, b in zip(cuts[:-1], cuts[1:]):
        m = 0.5 * (a + b)
        sm = np.sqrt(max(R * R - m * m, 0.0))
        top_is_s, bot_is_s = sm < y1, -sm > y0
        top, bot = (sm if top_is_s else y1), (-sm if bot_is_s else y0)
        if top <= bot:
            continue
        S = _prim(b, R) - _prim(a, R)  # ∫ s dx
        area += (S if top_is_s else y1 * (b - a)) - (-S if bot_is_s else y0 * (b - a))
    return float(area)


def coverage(width: int, view: float, R: float) -> np.ndarray:
    """Exact fraction of each pixel covered by the disk of radius R centred in a square view of side view."""
    px = view / width
    edges = -view / 2 + px * np.arange(width + 1)
    x0, x1 = edges[None, :-1], edges[None, 1:]
    y1, y0 = (view / 2 - px * np.arange(width))[:, None], (view / 2 - px * np.arange(1, width + 1))[:, None]
    # a pixel whose nearest point lies outside the disk is uncovered, one whose farthest corner lies inside it
    # is covered; only the pixels the rim crosses (O(width) of them) need the exact area
    near = np.hypot(np.clip(0.0, x0, x1), np.clip(0.0, y0, y1))
    far = np.hypot(np.maximum(abs(x0), abs(x1)), np.maximum(abs(y0), abs(y1)))
    cov = np.where(far <= R, 1.0, 0.0)
    for i, j in zip(*np.nonzero((near < R) & (far > R))):   # rows: y from the top
        cov[i, j] = rect_disk_area(edges[j], edges[j + 1], y0[i, 0], y1[i, 0], R) / (px * px)
    return np.clip(cov, 0.0, 1.0)


def expected(**o) -> np.ndarray:
    p = params(**o)
    c = coverage(p["width"], p["view"] * p["radius"], p["radius"])
    a = 0.0 if p["max_depth"] == 0 else p["rho"]   # the sphere's directional albedo; 0 at depth 0 (black)
    v = p["L_env"] * (1 - (1 - a) * c)
    return np.repeat(v[:, :, None], 3, axis=2)


def tessellated(expected, ex, **o) -> np.ndarray:
    """L_env [1 − (1 − ρ) c] with c the coverage of the one mesh sent (`expected`, the disk's, is not used)."""
    from .mesh_furnace import projected_coverage

    p = params(**o)
    (sh,) = ex.shapes
    c = projected_coverage(sh.vertices, ex.sensor)
    a = 0.0 if p["max_depth"] == 0 else p["rho"]
    return np.repeat((p["L_env"] * (1 - (1 - a) * c))[:, :, None], 3, axis=2)
