r"""Direct lighting by a Lambertian emitter of radiance L onto a Lambertian receiver: form factors.

Three configurations (the ``geometry`` parameter), each with the receiver point at the origin, its normal +z.
The irradiance is E = π L F with F the differential-area-to-area form factor, and the receiver's radiance is
ρE/π = ρ L F. Probe 0 measures E (irradiance probe); probe 1 is a radiance ray looking down at the receiver
point (a white-ish Lambertian plane), which measures ρE/π. The emitter is black (ρ = 0) and the receiver is a
plane that cannot see itself, so the result holds at any max_depth ≥ 1 (and −1).

Depth 0. ``max_depth`` counts scattering events, and the irradiance probe's own virtual vertex is not one (its
direct light is the emission seen from the probe point), so E = π L F at every depth, 0 included. The radiance
probe sees the receiver, which does not emit: its light has scattered once, so at max_depth = 0 it is 0.

- ``disk``: a disk of radius a, coaxial, at height h, facing down: F = a²/(a² + h²).
- ``parallel_rect``: an a × b rectangle parallel to the receiver at height c with one corner above the point:
  F = (1/2π)[A/√(1+A²) atan(B/√(1+A²)) + B/√(1+B²) atan(A/√(1+B²))], A = a/c, B = b/c.
- ``perpendicular_rect``: a b × c rectangle in the plane x = a, spanning y ∈ [0, b], z ∈ [0, c = h], facing
  the point: F by Lambert's contour integral for a polygon seen from a point (exact),
  F = (1/2π) Σ_i γ_i n·(r_i × r_{i+1})/|r_i × r_{i+1}|, with r_i the unit vectors to the vertices and γ_i the
  angle between consecutive ones.
Sources: Howell, "A Catalog of Radiation Heat Transfer Configuration Factors" (disk coaxial with a differential
element; element to a parallel rectangle with one corner above it; element to a perpendicular rectangle), and
Lambert's contour formula (e.g. Baum, Rushmeier & Winget 1989). The tests check the parallel-rectangle closed
form against the contour integral.
"""

from __future__ import annotations

import numpy as np

from reference_renderer.scene import (Disk, Emission, Integrator, IrradianceProbe, Material, Probe, RadianceProbe,
                                      Rectangle, Scene)

from ._params import Param, resolve

NAME = "form_factors"
PARAMETERS = {
    "geometry": Param("disk", str, "disk, parallel_rect or perpendicular_rect",
                      choices=("disk", "parallel_rect", "perpendicular_rect")),
    "L": Param(2.0, float, "emitter radiance", 0.0, None),
    "rho": Param(0.7, float, "receiver albedo", 0.0, 1.0),
    "a": Param(0.5, float, "disk radius / rectangle side a / distance a", 0.0, None, open_lo=True),
    "b": Param(0.8, float, "rectangle side b", 0.0, None, open_lo=True),
    "h": Param(0.8, float, "height h of the disk / c of the rectangles", 0.0, None, open_lo=True),
    "nee": Param(True, bool, "next-event estimation with MIS"),
    "max_depth": Param(-1, int, "scattering events, -1 = unbounded (the result holds for any >= 1)", -1, 100000),
}


def params(**o) -> dict:
    return resolve(NAME, PARAMETERS, o)


def polygon_form_factor(verts: np.ndarray, n=np.array([0.0, 0.0, 1.0])) -> float:
    """Point-to-polygon form factor by Lambert's contour integral (exact; float64):
    F = (1/2π) Σ_i γ_i  n·(r_i × r_{i+1}) / |r_i × r_{i+1}|, with r_i the unit vectors to the vertices (taken
    counter-clockwise seen from the point) and γ_i the angle between r_i and r_{i+1}."""
    r = verts / np.linalg.norm(verts, axis=1, keepdims=True)
    f = 0.0
    for i in range(len(r)):
        p, q = r[i], r[(i + 1) % len(r)]
        c = np.cross(p, q)
        s = np.linalg.norm(c)
        if s == 0:
            continue
        f += np.arctan2(s, p @ q) * (n @ c) / s
    return abs(f) / (2 * np.pi)


def form_factor(p) -> float:
    a, b, h = p["a"], p["b"], p["h"]
    if p["geometry"] == "disk":
        return a * a / (a * a + h * h)
    if p["geometry"] == "parallel_rect":
        A, B = a / h, b / h
        return (A / np.sqrt(1 + A * A) * np.arctan(B / np.sqrt(1 + A * A))
                + B / np.sqrt(1 + B * B) * np.arctan(A / np.sqrt(1 + B * B))) / (2 * np.pi)
    # perpendicular: the rectangle x = a spanning y ∈ [0, b], z ∈ [0, h], by the exact contour integral
    return polygon_form_factor(np.array([[a, 0, 0], [a, b, 0], [a, b, h], [a, 0, h]], float))


def scene(**o) -> Scene:
    p = params(**o)
    a, b, h = p["a"], p["b"], p["h"]
    em = Emission(radiance=p["L"])
    if p["geometry"] == "disk":
        emitter = Disk(center=(0, 0, h), normal=(0, 0, -1), radius=a, material="black", emission=em)
    elif p["geometry"] == "parallel_rect":
        # corner above the origin; edge_u × edge_v points down (−z), towards the receiver
        emitter = Rectangle(corner=(0, 0, h), edge_u=(0, b, 0), edge_v=(a, 0, 0), material="black", emission=em)
    else:
        # in the plane x = a, facing −x (towards the receiver point at the origin)
        emitter = Rectangle(corner=(a, 0, 0), edge_u=(0, 0, h), edge_v=(0, b, 0), material="black", emission=em)
    size = 20 * max(a, b, h)
    receiver = Rectangle(corner=(-size, -size, 0), edge_u=(2 * size, 0, 0), edge_v=(0, 2 * size, 0),
                         material="receiver")
    look = (-0.3 * h, -0.2 * h, 0.5 * h) if p["geometry"] != "parallel_rect" else (-0.3 * h, -0.25 * h, 0.5 * h)
    d = -np.asarray(look) / np.linalg.norm(look)
    return Scene(name=NAME,
                 sensor=Probe(rays=[RadianceProbe(look, tuple(d))],
                              irradiance=[IrradianceProbe((0, 0, 0), (0, 0, 1))]),
                 materials={"black": Material("lambert", albedo=0.0),
                            "receiver": Material("lambert", albedo=p["rho"])},
                 shapes=[emitter, receiver],
                 integrator=Integrator(max_depth=p["max_depth"], nee=p["nee"])).validate()


def expected(**o) -> np.ndarray:
    p = params(**o)
    F = form_factor(p)
    E = np.pi * p["L"] * F
    Lr = 0.0 if p["max_depth"] == 0 else p["rho"] * E / np.pi   # the receiver's reflected radiance
    v = np.array([Lr, E])  # radiance probe first, then the irradiance probe
    return np.repeat(v[None, :, None], 3, axis=2)
