r"""Interior of a uniformly emitting Lambertian sphere (the furnace that has a closed form at every depth).

Scene: a sphere of radius R (1 by default) seen from a camera at its centre; every point emits L_e towards the
inside and reflects as a Lambertian surface of albedo ρ.

Closed form. By symmetry the outgoing radiance L is the same at every point and in every direction. Each point
sees only the sphere, so its incident radiance is L from every direction of its hemisphere and the
irradiance is E = πL. A Lambertian surface returns L_r = ρE/π = ρL, so the rendering equation becomes the
scalar Fredholm equation of the second kind L = L_e + ρL, solved by the Neumann series

    L = L_e Σ_{j≥0} ρ^j = L_e / (1 − ρ)        (ρ < 1).

Truncated at ``max_depth`` = k scattering events (the path stops after k bounces), only the terms j ≤ k remain:

    L_k = L_e (1 − ρ^{k+1}) / (1 − ρ)     (and L_e (k + 1) for ρ = 1).

The result holds for any radius and any camera inside the sphere, and for every pixel: the expected image is
constant. The argument needs only that every point sees the enclosure, so it holds for any closed enclosure of
uniform L_e and ρ: the inscribed icosphere an outside renderer is sent changes nothing (``TESSELLATION``; the
camera must still lie inside it). Russian roulette and NEE do not change the expectation. Source: the interior-sphere (integrating-
sphere) argument is classical radiometry, e.g. Goral et al. 1984 and the furnace tests of pbrt-v4 §13.

Colour. ρ and L_e may each be an RGB triple (ρ_c, L_e,c). Transport is linear and a Lambertian BRDF ρ_c/π
couples no channel to another, so each channel c obeys its own scalar equation L_c = L_e,c + ρ_c L_c and

    L_c = L_e,c / (1 − ρ_c),      L_k,c = L_e,c (1 − ρ_c^{k+1}) / (1 − ρ_c)      (c = R, G, B).

The estimator, though, couples the channels: all three share one path, and roulette survives with
q = min(1, max_c β_c), the largest channel of the throughput, dividing every channel by the same q. Each
channel's estimate stays unbiased for any q > 0 (E[β_c 1{u < q}/q] = β_c), but only a scene with distinct
channels runs the RGB kernel (a grey one compiles -DGREY and carries one real), so such a scene is what judges
the RGB branches of the colour loads, the throughput and the film. A case with distinct channels is judged
on R, G and B (`channels`).
"""

from __future__ import annotations

import numpy as np

from ._params import Param, resolve
from reference_renderer.errors import InputError
from reference_renderer.scene import Camera, Emission, Integrator, Material, Scene, Sphere

NAME = "interior_sphere"

PARAMETERS = {
    "rho": Param(0.5, float, "Lambertian albedo ρ (grey, or [r, g, b])", 0.0, 1.0, rgb=True),
    "Le": Param(1.0, float, "emitted radiance L_e (grey, or [r, g, b])", 0.0, None, rgb=True),
    "max_depth": Param(-1, int, "scattering events, -1 = unbounded (needs rr)", -1, 100000),
    "nee": Param(False, bool, "next-event estimation with MIS"),
    "rr": Param("throughput", str, "Russian roulette", choices=("off", "throughput")),
    "rr_start": Param(1, int, "scattering events before roulette starts", 0, None),
    "radius": Param(1.0, float, "sphere radius R", 0.0, None, open_lo=True),
    "width": Param(64, int, "image width", 1, None),
    "height": Param(64, int, "image height", 1, None),
}
TESSELLATION = "interior furnace: L = L_e/(1 - rho) holds for any closed enclosure (the icosphere sent)"
COMPARE_BASE = {"width": 32, "height": 32}
COMPARE_ROWS = ({"rho": 0.5}, {"rho": 0.9})
COMPARE_STIFF = ({"rho": 0.99},)


def params(**overrides) -> dict:
    p = resolve(NAME, PARAMETERS, overrides)
    if p["max_depth"] < 0 and max(_rgb(p["rho"])) >= 1.0:
        # L = L_e/(1 − ρ) diverges, and a path of throughput 1 survives roulette forever
        raise InputError("rho", "albedo 1 with unbounded depth has no finite solution (L = L_e/(1 − ρ))",
                         "give rho < 1, or max_depth >= 0")
    return p


def scene(**overrides) -> Scene:
    p = params(**overrides)
    s = Scene(
        name=NAME,
        sensor=Camera(type="perspective", position=(0, 0, 0), look_at=(0, 0, -1), up=(0, 1, 0), fov=90.0,
                      width=p["width"], height=p["height"]),
        materials={"wall": Material("lambert", albedo=p["rho"])},
        shapes=[Sphere(center=(0, 0, 0), radius=p["radius"], orientation="inward", material="wall",
                       emission=Emission(radiance=p["Le"]))],
        integrator=Integrator(max_depth=p["max_depth"], nee=p["nee"], rr=p["rr"], rr_start=p["rr_start"]),
    )
    return s.validate()


def expected_value(rho: float, Le: float, max_depth: int) -> float:
    """L_e(1 − ρ^{k+1})/(1 − ρ), or L_e/(1 − ρ) for k = −1, in float64."""
    rho, Le = float(rho), float(Le)
    if max_depth < 0:
        if rho >= 1.0:
            return float("inf")
        return Le / (1.0 - rho)
    if rho == 1.0:
        return Le * (max_depth + 1)
    # -expm1((k+1) log ρ) = 1 − ρ^{k+1} without cancellation for ρ → 1
    return Le * (-np.expm1((max_depth + 1) * np.log(rho)) if rho > 0 else 1.0) / (1.0 - rho)


def _rgb(x) -> tuple[float, float, float]:
    return tuple(float(c) for c in x) if isinstance(x, tuple) else (float(x),) * 3


def channels(**overrides) -> tuple[int, ...]:
    """The channels the gate judges: G alone when R = G = B (a grey scene carries one real for all three),
    R, G and B when ρ or L_e has distinct channels."""
    p = params(**overrides)
    grey = len(set(_rgb(p["rho"]))) == 1 and len(set(_rgb(p["Le"]))) == 1
    return (1,) if grey else (0, 1, 2)


def expected(**overrides) -> np.ndarray:
    """Per channel c: L_e,c (1 − ρ_c^{k+1}) / (1 − ρ_c), the same in every pixel."""
    p = params(**overrides)
    v = [expected_value(r, e, p["max_depth"]) for r, e in zip(_rgb(p["rho"]), _rgb(p["Le"]))]
    return np.broadcast_to(np.array(v, dtype=np.float64), (p["height"], p["width"], 3)).copy()
