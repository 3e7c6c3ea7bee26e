r"""Generalized furnace: a closed, non-convex scene of mixed albedos whose emission makes the solution constant.

Scene: a closed room (six inward rectangles) holding a box mesh, a sphere and a disk, each surface i Lambertian
with its own albedo ρ_i and emitting L_e,i = (1 − ρ_i) L₀ on its front side; a perspective camera inside.

Closed form. Put L ≡ L₀ into the rendering equation: every point sees only surfaces of the closed scene, so
its incident radiance is L₀ from every direction and L_o = L_e + ρ_i L₀ = (1 − ρ_i) L₀ + ρ_i L₀ = L₀. The
equation is a contraction (ρ_i < 1), so L₀ is its only solution: every pixel equals L₀ whatever the geometry,
occlusion and albedo mix (the "generalized furnace" of Szirmay-Kalos et al., Computer Graphics Forum 2002, with
L_e = (1 − a(x, ω_o)) L₀, a the directional albedo; for Lambertian surfaces a = ρ). Any error in visibility,
emission, NEE/MIS weighting or BSDF sampling shows up as a departure from L₀. Unbounded depth only: truncated
sums have no closed form here.
"""

from __future__ import annotations

import numpy as np

from reference_renderer.scene import (Camera, Disk, Emission, Integrator, Material, Mesh, Rectangle, Scene,
                                      Sphere)

from ._params import Param, resolve

NAME = "generalized_furnace"
PARAMETERS = {
    "L0": Param(1.0, float, "the constant solution L₀", 0.0, None, open_lo=True),
    "rho_max": Param(0.8, float, "largest albedo of the mix", 0.0, 0.99),
    "nee": Param(True, bool, "next-event estimation with MIS"),
    "scale": Param(1.0, float, "scene scale", 0.0, None, open_lo=True),
    "width": Param(32, int, "image width (= height)", 1, 4096),
}
TESSELLATION = "generalized furnace: L = L0 holds for any closed scene (icosphere and polygon sent)"
COMPARE_BASE = {"width": 32}
COMPARE_ROWS = ({},)


def params(**o) -> dict:
    return resolve(NAME, PARAMETERS, o)


def _box_mesh(lo, hi):
    """A closed box, outward faces (counter-clockwise seen from outside)."""
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    v = np.array([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
                  [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]], float)
    f = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                  [2, 3, 7], [2, 7, 6], [1, 2, 6], [1, 6, 5], [0, 4, 7], [0, 7, 3]])
    return v, f


def scene(**o) -> Scene:
    p = params(**o)
    s, L0, rm = p["scale"], p["L0"], p["rho_max"]
    rhos = {"floor": rm, "ceiling": 0.3 * rm, "walls": 0.6 * rm, "box": 0.9 * rm, "ball": 0.2 * rm, "disk": 0.75 * rm}
    mats = {k: Material("lambert", albedo=v) for k, v in rhos.items()}
    em = {k: Emission(radiance=(1 - v) * L0) for k, v in rhos.items()}
    a, b, c = 2.0 * s, 1.6 * s, 1.2 * s
    room = [  # (corner, u, v, material): u × v points into the room
        ((0, 0, 0), (a, 0, 0), (0, b, 0), "floor"), ((0, 0, c), (0, b, 0), (a, 0, 0), "ceiling"),
        ((0, 0, 0), (0, 0, c), (a, 0, 0), "walls"), ((0, b, 0), (a, 0, 0), (0, 0, c), "walls"),
        ((0, 0, 0), (0, b, 0), (0, 0, c), "walls"), ((a, 0, 0), (0, 0, c), (0, b, 0), "walls")]
    shapes = [Rectangle(corner=cr, edge_u=u, edge_v=v, material=m, emission=em[m]) for cr, u, v, m in room]
    bv, bf = _box_mesh((0.3 * s, 0.3 * s, 0.0), (0.9 * s, 0.8 * s, 0.7 * s))
    shapes.append(Mesh(vertices=bv, faces=bf, material="box", emission=em["box"]))
    shapes.append(Sphere(center=(1.4 * s, 1.0 * s, 0.35 * s), radius=0.3 * s, material="ball", emission=em["ball"]))
    shapes.append(Disk(center=(1.2 * s, 0.4 * s, 0.9 * s), normal=(0.3, -0.2, -1.0), radius=0.25 * s,
                       material="disk", emission=Emission(radiance=(1 - rhos["disk"]) * L0, two_sided=True)))
    return Scene(name=NAME,
                 sensor=Camera(position=(1.9 * s, 1.5 * s, 1.1 * s), look_at=(0.6 * s, 0.5 * s, 0.3 * s),
                               up=(0, 0, 1), fov=70, width=p["width"], height=p["width"]),
                 materials=mats, shapes=shapes, integrator=Integrator(nee=p["nee"])).validate()


def expected(**o) -> np.ndarray:
    p = params(**o)
    return np.full((p["width"], p["width"], 3), p["L0"])
