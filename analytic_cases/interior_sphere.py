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
constant. Russian roulette and NEE do not change the expectation. Source: the interior-sphere (integrating-
sphere) argument is classical radiometry, e.g. Goral et al. 1984 and the furnace tests of pbrt-v4 §13.
"""

from __future__ import annotations

import numpy as np

from ._params import Param, resolve
from reference_renderer.scene import Camera, Emission, Integrator, Material, Scene, Sphere

NAME = "interior_sphere"

PARAMETERS = {
    "rho": Param(0.5, float, "Lambertian albedo ρ", 0.0, 1.0),
    "Le": Param(1.0, float, "emitted radiance L_e (grey)", 0.0, None),
    "max_depth": Param(-1, int, "scattering events, -1 = unbounded (needs rr)", -1, 100000),
    "nee": Param(False, bool, "next-event estimation with MIS"),
    "rr": Param("throughput", str, "Russian roulette", choices=("off", "throughput")),
    "rr_start": Param(1, int, "scattering events before roulette starts", 0, None),
    "radius": Param(1.0, float, "sphere radius R", 0.0, None, open_lo=True),
    "width": Param(64, int, "image width", 1, None),
    "height": Param(64, int, "image height", 1, None),
}


def params(**overrides) -> dict:
    return resolve(NAME, PARAMETERS, overrides)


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


def expected(**overrides) -> np.ndarray:
    p = params(**overrides)
    v = expected_value(p["rho"], p["Le"], p["max_depth"])
    return np.full((p["height"], p["width"], 3), v, dtype=np.float64)
