r"""A closed box with uniform albedo and a point source (the CIE 171:2006 style inter-reflection test).

Scene: an a × b × c box of six inward-facing Lambertian rectangles of albedo ρ, a point source of intensity I
(flux Φ = 4πI) inside. Irradiance probes are spread uniformly at random over the walls (area-weighted, from
the case's ``layout_seed``).

Closed form. All the flux that leaves the source or a wall lands on a wall (the box is closed), and a fraction
ρ of what lands is re-emitted: the total flux arriving on the walls is Φ_in = Φ + ρΦ_in = Φ/(1 − ρ), so the
area-mean irradiance is exactly ⟨E⟩ = Φ / (S_T (1 − ρ)), S_T the total wall area, whatever the source position
Truncated at k scattering events (the probe's own virtual vertex does not count), the flux that arrives has
scattered at most k times: ⟨E_k⟩ = Φ(1 − ρ^{k+1})/(S_T(1 − ρ)); depth 0 is the direct light, Φ/S_T.

Test. The mean of the probe values is an unbiased estimate of ⟨E⟩ because the probe positions are uniform over
the walls; its standard error comes from the spread between probes (which includes the Monte Carlo noise of each
probe), so only the whole-image test applies to this case, not per-probe tests.
Source: CIE 171:2006, "Test cases to assess the accuracy of lighting computer programs", §5.
"""

from __future__ import annotations

import numpy as np

from reference_renderer.scene import Integrator, IrradianceProbe, Material, PointLight, Probe, Rectangle, Scene

from ._params import Param, resolve

NAME = "closed_box"
PER_PIXEL = False  # the closed form is for the area mean only
PARAMETERS = {
    "rho": Param(0.5, float, "wall albedo ρ", 0.0, 0.9999),
    "I": Param(1.0, float, "source intensity I (W/sr)", 0.0, None),
    "size": Param((2.0, 1.5, 1.0), tuple, "box sides a, b, c"),
    "source": Param((0.7, 0.4, 0.6), tuple, "source position, as fractions of the sides"),
    "probes": Param(256, int, "number of irradiance probes", 2, 100000),
    "max_depth": Param(-1, int, "scattering events, -1 = unbounded", -1, 100000),
    "nee": Param(True, bool, "next-event estimation with MIS"),
    "layout_seed": Param(12345, int, "seed of the probe positions", 0, None),
}


def params(**o) -> dict:
    return resolve(NAME, PARAMETERS, o)


def _walls(a, b, c):
    """(corner, edge_u, edge_v) with edge_u × edge_v pointing into the box."""
    return [((0, 0, 0), (a, 0, 0), (0, b, 0)),   # floor z = 0, normal +z
            ((0, 0, c), (0, b, 0), (a, 0, 0)),   # ceiling, normal −z
            ((0, 0, 0), (0, 0, c), (a, 0, 0)),   # y = 0, normal +y
            ((0, b, 0), (a, 0, 0), (0, 0, c)),   # y = b, normal −y
            ((0, 0, 0), (0, b, 0), (0, 0, c)),   # x = 0, normal +x
            ((a, 0, 0), (0, 0, c), (0, b, 0))]   # x = a, normal −x


def _probes(p):
    a, b, c = p["size"]
    walls = _walls(a, b, c)
    areas = np.array([np.linalg.norm(np.cross(u, v)) for _, u, v in walls])
    rng = np.random.default_rng(p["layout_seed"])
    w = rng.choice(6, size=p["probes"], p=areas / areas.sum())
    uv = rng.random((p["probes"], 2))
    out = []
    for k, (s, t) in zip(w, uv):
        o, u, v = (np.asarray(x, float) for x in walls[k])
        n = np.cross(u, v)
        out.append((tuple(o + s * u + t * v), tuple(n / np.linalg.norm(n))))
    return out, areas.sum()


def scene(**o) -> Scene:
    p = params(**o)
    a, b, c = (float(x) for x in p["size"])
    probes, _ = _probes(p)
    src = tuple(f * s for f, s in zip(p["source"], (a, b, c)))
    return Scene(name=NAME, sensor=Probe(irradiance=[IrradianceProbe(q, n) for q, n in probes]),
                 materials={"wall": Material("lambert", albedo=p["rho"])},
                 shapes=[Rectangle(corner=cr, edge_u=u, edge_v=v, material="wall") for cr, u, v in _walls(a, b, c)],
                 point_lights=[PointLight(src, p["I"])],
                 integrator=Integrator(max_depth=p["max_depth"], nee=p["nee"])).validate()


def expected_mean(**o) -> float:
    p = params(**o)
    _, S = _probes(p)
    rho, k, phi = p["rho"], p["max_depth"], 4 * np.pi * p["I"]
    series = 1 / (1 - rho) if k < 0 else ((1 - rho ** (k + 1)) / (1 - rho) if rho < 1 else float(k + 1))
    return phi * series / S


def expected(**o) -> np.ndarray:
    """The area mean for every probe (only the mean over probes is a closed form: see PER_PIXEL)."""
    p = params(**o)
    return np.full((1, p["probes"], 3), expected_mean(**o))
