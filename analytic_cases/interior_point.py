r"""A point source inside a Lambertian sphere.

Scene: a sphere of radius R and albedo ρ (no emission) with an isotropic point source of intensity I at x_s;
probe rays from the centre measure the wall radiance L(x).

Closed form. The direct irradiance is E_d(x) = I cos θ / d² (d = |x − x_s|, θ between the inward normal and
x_s − x). All the flux Φ = 4πI lands on the wall, so ⟨E_d⟩ = Φ/A with A = 4πR². The first reflection gives
L₁ = ρE_d/π; as for the emitting cap, every later bounce sees the uniform mean, L_{j+1} = ρ⟨L_j⟩, so

    L(x) = (ρ/π) [ I cos θ / d² + ρΦ / (A(1 − ρ)) ]

and, truncated at k ≥ 1 scattering events, L_k = (ρ/π)[I cos θ/d² + (Φ/A) ρ(1 − ρ^{k−1})/(1 − ρ)] (L_0 = 0: the
point source itself is never seen). Point sources are reached only by NEE, whatever the integrator's setting.
"""

from __future__ import annotations

import numpy as np

from reference_renderer.scene import Integrator, Material, PointLight, Probe, RadianceProbe, Scene, Sphere

from ._geometry import fibonacci_directions
from ._params import Param, resolve

NAME = "interior_point"
PARAMETERS = {
    "rho": Param(0.5, float, "Lambertian albedo ρ", 0.0, 0.9999),
    "I": Param(2.0, float, "intensity I (W/sr)", 0.0, None),
    "offset": Param(0.4, float, "distance of the source from the centre, in units of R", 0.0, 0.9),
    "max_depth": Param(-1, int, "scattering events, -1 = unbounded", -1, 100000),
    "radius": Param(1.0, float, "sphere radius R", 0.0, None, open_lo=True),
    "probes": Param(48, int, "number of probe rays", 1, 100000),
}


def params(**o) -> dict:
    return resolve(NAME, PARAMETERS, o)


def _geometry(p):
    d = fibonacci_directions(p["probes"])
    xs = np.array([0.6, -0.48, 0.64]) * p["offset"] * p["radius"]
    return d, xs


def scene(**o) -> Scene:
    p = params(**o)
    d, xs = _geometry(p)
    return Scene(name=NAME, sensor=Probe(rays=[RadianceProbe((0.0, 0.0, 0.0), tuple(v)) for v in d]),
                 materials={"wall": Material("lambert", albedo=p["rho"])},
                 shapes=[Sphere(radius=p["radius"], orientation="inward", material="wall")],
                 point_lights=[PointLight(tuple(xs), p["I"])],
                 integrator=Integrator(max_depth=p["max_depth"], nee=True)).validate()


def expected(**o) -> np.ndarray:
    p = params(**o)
    d, xs = _geometry(p)
    R, rho, I, k = p["radius"], p["rho"], p["I"], p["max_depth"]
    x = d * R
    dv = xs - x
    dist = np.linalg.norm(dv, axis=1)
    cos = np.einsum("ij,ij->i", -d, dv / dist[:, None])
    flux_per_area = 4 * np.pi * I / (4 * np.pi * R * R)
    if k == 0:
        v = np.zeros(len(d))
    else:
        series = rho / (1 - rho) if k < 0 else (rho * (1 - rho ** (k - 1)) / (1 - rho) if rho < 1 else k - 1.0)
        v = rho / np.pi * (I * cos / dist ** 2 + flux_per_area * series)
    return np.repeat(v[None, :, None], 3, axis=2)
