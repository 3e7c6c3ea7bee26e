r"""Interior of a Lambertian sphere that emits only from a spherical cap (non-uniform emission).

Scene: a sphere of radius R, albedo ρ, emitting L_e where the direction from the centre lies within the cap
cos θ ≥ c about the z axis, nothing elsewhere. Probe rays from an interior point x₀ measure L(x) at the wall
points x they hit.

Closed form. For any point of a sphere the form factor to a wall element dA is dA/A (the classical property of
the sphere: cos θ cos θ' / (π d²) = 1/(4πR²) for two points of one sphere). So the irradiance at every wall
point is E = π⟨L⟩ with ⟨L⟩ the area mean of the outgoing radiance: the transport kernel is rank one, and

    L(x) = L_e(x) + ρ⟨L⟩,   ⟨L⟩ = ⟨L_e⟩ + ρ⟨L⟩  ⇒  L(x) = L_e(x) + ρ⟨L_e⟩/(1 − ρ),   ⟨L_e⟩ = L_e (1 − c)/2.

Truncated at k scattering events each bounce adds ρ^j ⟨L_e⟩ (j = 1..k): L_k(x) = L_e(x) + ⟨L_e⟩ ρ(1 − ρ^k)/(1 − ρ).
Probe directions closer than 1° to the cap's rim are dropped so that no probe straddles the discontinuity.
Sources: the sphere's uniform form factor (e.g. Howell's catalogue; Goebel 1967 on integrating spheres).
"""

from __future__ import annotations

import numpy as np

from reference_renderer.scene import Emission, Integrator, Material, Probe, RadianceProbe, Scene, Sphere

from ._geometry import fibonacci_directions, sphere_exit
from ._params import Param, resolve

NAME = "interior_cap"
PARAMETERS = {
    "rho": Param(0.6, float, "Lambertian albedo ρ", 0.0, 0.9999),
    "Le": Param(2.0, float, "cap radiance L_e", 0.0, None),
    "cos_cap": Param(0.5, float, "cosine of the cap half-angle c", -0.99, 0.99),
    "max_depth": Param(-1, int, "scattering events, -1 = unbounded", -1, 100000),
    "nee": Param(True, bool, "next-event estimation with MIS"),
    "radius": Param(1.5, float, "sphere radius R", 0.0, None, open_lo=True),
    "probes": Param(64, int, "number of probe rays", 1, 100000),
}


def params(**o) -> dict:
    return resolve(NAME, PARAMETERS, o)


def _probes(p):
    d = fibonacci_directions(2 * p["probes"])
    x0 = np.array([0.2, -0.1, 0.15]) * p["radius"]
    x = sphere_exit(x0, d, p["radius"])  # the wall point each ray hits (float64)
    cz = x[:, 2] / p["radius"]
    margin = np.cos(np.arccos(np.clip(p["cos_cap"], -1, 1)) - np.radians(1)) - p["cos_cap"]
    keep = np.abs(cz - p["cos_cap"]) > abs(margin)
    return x0, d[keep][: p["probes"]], cz[keep][: p["probes"]]


def scene(**o) -> Scene:
    p = params(**o)
    x0, d, _ = _probes(p)
    return Scene(name=NAME, sensor=Probe(rays=[RadianceProbe(tuple(x0), tuple(v)) for v in d]),
                 materials={"wall": Material("lambert", albedo=p["rho"])},
                 shapes=[Sphere(radius=p["radius"], orientation="inward", material="wall",
                                emission=Emission(radiance=p["Le"], profile="cap", axis=(0, 0, 1),
                                                  cos_theta=p["cos_cap"]))],
                 integrator=Integrator(max_depth=p["max_depth"], nee=p["nee"])).validate()


def expected(**o) -> np.ndarray:
    p = params(**o)
    _, _, cz = _probes(p)
    rho, k = p["rho"], p["max_depth"]
    mean_le = p["Le"] * (1 - p["cos_cap"]) / 2
    series = rho / (1 - rho) if k < 0 else (rho * (1 - rho ** k) / (1 - rho) if rho < 1 else float(k))
    v = np.where(cz >= p["cos_cap"], p["Le"], 0.0) + mean_le * series
    return np.repeat(v[None, :, None], 3, axis=2)
