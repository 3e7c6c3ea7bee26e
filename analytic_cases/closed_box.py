r"""A closed box with uniform albedo and a point source (the CIE 171:2006 style inter-reflection test).

Scene: an a × b × c box of six inward-facing Lambertian rectangles of albedo ρ, a point source of intensity I
(flux Φ = 4πI) inside. Irradiance probes are spread uniformly at random over the walls (area-weighted, from
the case's ``layout_seed``).

Closed form. All the flux that leaves the source or a wall lands on a wall (the box is closed), and a fraction
ρ of what lands is re-emitted: the total flux arriving on the walls is Φ_in = Φ + ρΦ_in = Φ/(1 − ρ), so the
area-mean irradiance is exactly ⟨E⟩ = Φ / (S_T (1 − ρ)), S_T the total wall area, whatever the source position
Truncated at k scattering events (the probe's own virtual vertex does not count), the flux that arrives has
scattered at most k times: ⟨E_k⟩ = Φ(1 − ρ^{k+1})/(S_T(1 − ρ)); depth 0 is the direct light, Φ/S_T.

Test. The probe positions are uniform over the walls, so the mean of the probe values estimates ⟨E⟩ without
bias. The direct part E_d(x) = I cos θ/d² is known at each probe (nothing occludes the source in an empty box)
and its area mean is Φ/S_T, so it serves as a control variate: ``expected`` gives E_d(x_i) + C per probe with
C = ⟨E⟩ − Φ/S_T the area mean of the inter-reflected part, and the whole-image test compares the mean of
m_i − E_d(x_i) with C. Its standard error comes from the spread of m_i − E_d(x_i) between probes (which holds
both the Monte Carlo noise and the spatial variation of the indirect light). Per-probe tests do not apply: the
indirect light at one point has no closed form.
Source: CIE 171:2006, "Test cases to assess the accuracy of lighting computer programs", §5.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from reference_renderer.scene import Integrator, IrradianceProbe, Material, PointLight, Probe, Rectangle, Scene

from ._params import Param, resolve

NAME = "closed_box"
PER_PIXEL = False  # the closed form is for the area mean only
PARAMETERS = {
    "rho": Param(0.5, float, "wall albedo ρ", 0.0, 0.9999),
    "I": Param(1.0, float, "source intensity I (W/sr)", 0.0, None),
    "size": Param((2.0, 1.5, 1.0), tuple, "box sides a, b, c"),
    # a source δ from a wall puts most of its flux on a spot of size ~δ there, which the probes' paths reach
    # with probability ~δ² and a weight ~1/δ²: the estimate's variance grows as 1/δ² (heavy-tailed at a
    # small budget), so the source keeps 5 % of each side from the walls
    "source": Param((0.7, 0.4, 0.6), tuple, "source position, as fractions of the sides, each in [0.05, 0.95]",
                    0.05, 0.95),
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
    """The probes' points and normals ((N, 3) arrays, read-only) and the total wall area S_T."""
    return _layout(tuple(float(x) for x in p["size"]), int(p["probes"]), int(p["layout_seed"]))


@lru_cache(maxsize=8)
def _layout(size, probes, layout_seed):
    walls = _walls(*size)
    areas = np.array([np.linalg.norm(np.cross(u, v)) for _, u, v in walls])
    rng = np.random.default_rng(layout_seed)
    w = rng.choice(6, size=probes, p=areas / areas.sum())
    uv = rng.random((probes, 2))
    o, u, v = (np.array([wall[j] for wall in walls], float)[w] for j in range(3))
    n = np.cross(u, v)
    pts = o + uv[:, :1] * u + uv[:, 1:] * v
    nrm = n / np.linalg.norm(n, axis=1, keepdims=True)
    pts.flags.writeable = nrm.flags.writeable = False
    return (pts, nrm), float(areas.sum())


def scene(**o) -> Scene:
    p = params(**o)
    a, b, c = (float(x) for x in p["size"])
    (pts, nrm), _ = _probes(p)
    src = tuple(f * s for f, s in zip(p["source"], (a, b, c)))
    return Scene(name=NAME, sensor=Probe(irradiance=[IrradianceProbe(q, n) for q, n in
                                                     zip(map(tuple, pts.tolist()), map(tuple, nrm.tolist()))]),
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


def direct(**o) -> np.ndarray:
    """E_d(x_i) = I cos θ_i / d_i² at each probe (float64)."""
    p = params(**o)
    a, b, c = (float(x) for x in p["size"])
    (x, n), _ = _probes(p)
    src = np.array([f * s for f, s in zip(p["source"], (a, b, c))])
    dv = src - x
    d2 = np.einsum("ij,ij->i", dv, dv)
    return p["I"] * np.maximum(np.einsum("ij,ij->i", n, dv), 0) / d2 ** 1.5


def expected(**o) -> np.ndarray:
    """Per probe: E_d(x_i) + C (see the docstring; only the mean over probes is tested, PER_PIXEL = False)."""
    p = params(**o)
    _, S = _probes(p)
    C = expected_mean(**o) - 4 * np.pi * p["I"] / S
    v = direct(**o) + C
    return np.repeat(v[None, :, None], 3, axis=2)
