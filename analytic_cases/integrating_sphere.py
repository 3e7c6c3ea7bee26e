r"""Integrating sphere with an absorbing port.

Scene: a sphere of radius R whose wall (albedo ρ) emits L_e uniformly, except a port — the cap around +z
covering a fraction f of the area (cos θ ≥ 1 − 2f) — which is black and does not emit. Probe rays from an
interior point measure the radiance of wall and port points (probes within 1° of the port's rim are dropped).

Closed form. The sphere's form factor from any point to a wall element is dA/A, so every point receives
E = π⟨L⟩ with ⟨L⟩ the area mean of the outgoing radiance; the port contributes nothing, so
⟨L⟩ = (1 − f)(L_e + ρ⟨L⟩) and the wall radiance is

    L_wall = L_e + ρ⟨L⟩ = L_e / (1 − ρ(1 − f)),     L_port = 0,

i.e. the classical sphere multiplier: each reflection keeps a fraction ρ(1 − f). Truncated at k scattering
events, L_wall,k = L_e Σ_{j=0..k} (ρ(1 − f))^j. Sources: Goebel, "Generalized integrating-sphere theory",
Applied Optics 6(1), 1967; Labsphere's integrating sphere theory notes (the multiplier ρ/(1 − ρ(1 − f)) is the
reflected part relative to the first reflection).
"""

from __future__ import annotations

import numpy as np

from reference_renderer.scene import Emission, Integrator, Material, Probe, RadianceProbe, Scene, Sphere

from ._geometry import fibonacci_directions, sphere_exit
from ._params import Param, resolve

NAME = "integrating_sphere"
PARAMETERS = {
    "rho": Param(0.9, float, "wall albedo ρ", 0.0, 1.0),
    "Le": Param(1.0, float, "wall radiance L_e", 0.0, None),
    "port": Param(0.05, float, "port area fraction f", 0.001, 0.5),
    "max_depth": Param(-1, int, "scattering events, -1 = unbounded", -1, 100000),
    "nee": Param(True, bool, "next-event estimation with MIS"),
    "radius": Param(1.0, float, "sphere radius R", 0.0, None, open_lo=True),
    "probes": Param(48, int, "number of probe rays", 1, 100000),
}


def params(**o) -> dict:
    return resolve(NAME, PARAMETERS, o)


def _probes(p):
    d = fibonacci_directions(4 * p["probes"])
    x0 = np.array([-0.1, 0.2, -0.3]) * p["radius"]
    cz = sphere_exit(x0, d, p["radius"])[:, 2] / p["radius"]
    c = 1 - 2 * p["port"]
    rim = abs(np.cos(np.arccos(c) - np.radians(1)) - c)
    keep = np.abs(cz - c) > rim
    # every port probe there is (the port is small), then wall probes up to the count
    port_idx = np.nonzero(keep & (cz >= c))[0]
    wall_idx = np.nonzero(keep & (cz < c))[0]
    idx = np.concatenate([port_idx[: p["probes"] // 4], wall_idx])[: p["probes"]]
    return x0, d[idx], cz[idx]


def scene(**o) -> Scene:
    p = params(**o)
    x0, d, _ = _probes(p)
    c = 1 - 2 * p["port"]
    return Scene(name=NAME, sensor=Probe(rays=[RadianceProbe(tuple(x0), tuple(v)) for v in d]),
                 materials={"wall": Material("lambert", albedo=p["rho"]), "port": Material("lambert", albedo=0.0)},
                 shapes=[Sphere(radius=p["radius"], orientation="inward", material="wall", cap_material="port",
                                cap_axis=(0, 0, 1), cap_cos=c,
                                # the wall emits: the cap around −z with cos ≥ −c is everything but the port
                                emission=Emission(radiance=p["Le"], profile="cap", axis=(0, 0, -1), cos_theta=-c))],
                 integrator=Integrator(max_depth=p["max_depth"], nee=p["nee"])).validate()


def expected(**o) -> np.ndarray:
    p = params(**o)
    _, _, cz = _probes(p)
    q, k = p["rho"] * (1 - p["port"]), p["max_depth"]
    wall = p["Le"] / (1 - q) if k < 0 else p["Le"] * (1 - q ** (k + 1)) / (1 - q)
    v = np.where(cz >= 1 - 2 * p["port"], 0.0, wall)
    return np.repeat(v[None, :, None], 3, axis=2)
