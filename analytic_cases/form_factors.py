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
Sides (``facing``, ``two_sided``). The emitter is a Lambertian surface of radiance L on its front side (the side
its normal faces) and, when ``two_sided``, on its back too; ``facing`` ``receiver`` turns its front towards the
receiver point, ``away`` turns it round (the same surface, its normal reversed). The receiver point sees the
emitter's inner side (the one towards it). E = ∫ L(ω) cos θ dω over the solid angle Ω the emitter subtends, so
E = πLF where the inner side emits and E = 0 exactly where it does not (a one-sided emitter turned away: every
path from the receiver that reaches the emitter meets its dark back, and the emitter is the only light). F is a
property of Ω alone: F = (1/π)∫_Ω cos θ dω does not involve the emitter's own cosine (it cancels in
dω = cos θ_q dA/r²), so both sides of a planar emitter have the same F, and a two-sided emitter gives
E = πLF whichever way it faces. Probe 1 then reads ρE/π: ρLF or 0.

With ``emitter_probes`` two more radiance probes look at the emitter's centre, obliquely, from the receiver's
side (probe 2) and from behind the emitter (probe 3). Each sees the emitter directly, so it reads L where the
side it sees emits and 0 where it does not (the emitter is black: ρ = 0 reflects nothing, at every depth, 0
included); every sample is exactly L or exactly 0. Inner side: L when facing receiver or two-sided; outer side: L
when facing away or two-sided.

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
    "facing": Param("receiver", str, "the emitter's front side faces the receiver point, or away from it",
                    choices=("receiver", "away")),
    "two_sided": Param(False, bool, "the emitter emits on both sides"),
    "emitter_probes": Param(False, bool, "two radiance probes that look at the emitter, from each side"),
    "nee": Param(True, bool, "next-event estimation with MIS"),
    "max_depth": Param(-1, int, "scattering events, -1 = unbounded (the result holds for any >= 1)", -1, 100000),
}

# `fredholm compare form_factors`: the defaults, and the emitter from both sides (one-sided turned away: E = 0 and a
# dark back; two-sided turned away: E = πLF and L on both sides)
COMPARE_NAMED = ({}, {"facing": "away", "emitter_probes": True},
                {"facing": "away", "two_sided": True, "emitter_probes": True})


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
    em = Emission(radiance=p["L"], two_sided=p["two_sided"])
    s = 1 if p["facing"] == "receiver" else -1   # s = −1 reverses the emitter's normal (its front faces away)
    centre, inner = _emitter_frame(p)
    if p["geometry"] == "disk":
        emitter = Disk(center=(0, 0, h), normal=(0, 0, -s), radius=a, material="black", emission=em)
    else:
        # parallel: corner above the origin, edge_u × edge_v = −z (down, towards the receiver); perpendicular: in
        # the plane x = a, edge_u × edge_v = −x (towards the receiver point at the origin); swapping the edges
        # reverses the normal
        eu, ev = ((0, b, 0), (a, 0, 0)) if p["geometry"] == "parallel_rect" else ((0, 0, h), (0, b, 0))
        corner = (0, 0, h) if p["geometry"] == "parallel_rect" else (a, 0, 0)
        emitter = Rectangle(corner=corner, edge_u=eu if s > 0 else ev, edge_v=ev if s > 0 else eu,
                            material="black", emission=em)
    size = 20 * max(a, b, h)
    receiver = Rectangle(corner=(-size, -size, 0), edge_u=(2 * size, 0, 0), edge_v=(0, 2 * size, 0),
                         material="receiver")
    look = (-0.3 * h, -0.2 * h, 0.5 * h) if p["geometry"] != "parallel_rect" else (-0.3 * h, -0.25 * h, 0.5 * h)
    d = -np.asarray(look) / np.linalg.norm(look)
    rays = [RadianceProbe(look, tuple(d))]
    if p["emitter_probes"]:
        for side in (1, -1):   # from the receiver's side, then from behind the emitter
            o = centre + 0.5 * h * (side * inner + 0.3 * ALONG)   # oblique: tilted along y, in the emitter's plane
            rays.append(RadianceProbe(tuple(o), tuple((centre - o) / np.linalg.norm(centre - o))))
    return Scene(name=NAME,
                 sensor=Probe(rays=rays,
                              irradiance=[IrradianceProbe((0, 0, 0), (0, 0, 1))]),
                 materials={"black": Material("lambert", albedo=0.0),
                            "receiver": Material("lambert", albedo=p["rho"])},
                 shapes=[emitter, receiver],
                 integrator=Integrator(max_depth=p["max_depth"], nee=p["nee"])).validate()


ALONG = np.array([0.0, 1.0, 0.0])   # a direction in the plane of every emitter geometry


def _emitter_frame(p) -> tuple[np.ndarray, np.ndarray]:
    """The emitter's centre and the unit normal of its inner side (the side towards the receiver point)."""
    a, b, h = p["a"], p["b"], p["h"]
    if p["geometry"] == "disk":
        return np.array([0.0, 0.0, h]), np.array([0.0, 0.0, -1.0])
    if p["geometry"] == "parallel_rect":
        return np.array([a / 2, b / 2, h]), np.array([0.0, 0.0, -1.0])
    return np.array([a, b / 2, h / 2]), np.array([-1.0, 0.0, 0.0])


def sides_emitting(p) -> tuple[bool, bool]:
    """(inner, outer): whether the emitter's side towards the receiver, and its other side, emit."""
    front_inner = p["facing"] == "receiver"
    return (front_inner or p["two_sided"], (not front_inner) or p["two_sided"])


def expected(**o) -> np.ndarray:
    p = params(**o)
    inner, outer = sides_emitting(p)
    E = np.pi * p["L"] * form_factor(p) if inner else 0.0   # the point sees the inner side only
    Lr = 0.0 if p["max_depth"] == 0 else p["rho"] * E / np.pi   # the receiver's reflected radiance
    v = [Lr, E]  # radiance probe first, then the irradiance probe
    if p["emitter_probes"]:
        v[1:1] = [p["L"] if inner else 0.0, p["L"] if outer else 0.0]   # radiance probes precede irradiance ones
    return np.repeat(np.array(v)[None, :, None], 3, axis=2)
