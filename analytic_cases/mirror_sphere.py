r"""Interior of an emitting Fresnel mirror sphere: every bounce of a chord has the same incidence angle.

Scene: a sphere of radius R, inward, a smooth conductor (brdfs/mirror: perfect specular reflection weighted by
the Fresnel reflectance R(θ) of n + ik) that also emits L_e uniformly towards the inside. Probe rays from an
interior point x₀ in directions d.

Closed form. A chord of a sphere meets the wall at the same angle at both ends, and its mirror reflection is
another chord of the same length and angle (the reflection keeps the plane through the centre and the angle to
the normal). So along the path every vertex has the same incidence θ: each adds L_e, scaled by R(θ) per earlier
bounce, and

    L = L_e Σ_{j≥0} R(θ)^j = L_e / (1 − R(θ)),    truncated at k bounces: L_e (1 − R^{k+1}) / (1 − R),

with cos θ = |d · n| at the first hit, computed in float64. Stiff at grazing angles, where R → 1 and paths are
long (roulette keeps them finite: the survival probability is R(θ) itself). Delta reflection: NEE plays no role.
"""

from __future__ import annotations

import numpy as np

from brdfs import microfacet as mf
from reference_renderer.scene import Emission, Integrator, Material, Probe, RadianceProbe, Scene, Sphere

from ._geometry import sphere_exit
from ._params import Param, resolve
from reference_renderer.errors import InputError

NAME = "mirror_sphere"
PARAMETERS = {
    "Le": Param(1.0, float, "wall radiance L_e", 0.0, None),
    "eta": Param(0.2, float, "index n", 0.01, 10.0),
    "k": Param(3.0, float, "extinction k", 0.0, 10.0),
    "max_depth": Param(-1, int, "scattering events, -1 = unbounded", -1, 100000),
    "min_cos": Param(0.05, float, "smallest |cos θ| among the probes (grazing)", 1e-3, 1.0),
    "probes": Param(16, int, "number of probe rays", 1, 10000),
    "radius": Param(1.0, float, "sphere radius R", 0.0, None, open_lo=True),
}


MAX_MEAN_BOUNCES = 1e6   # unbounded depth: the largest mean path length 1/(1 − R) a probe may ask for


def params(**o) -> dict:
    p = resolve(NAME, PARAMETERS, o)
    if p["max_depth"] < 0:
        # a chord's path has R(θ)^j weight after j bounces and roulette survives with R itself: its mean length
        # is 1/(1 − R) = L/L_e, infinite where R = 1 (a conductor with k = 0 and n < 1 reflects totally
        # beyond sin θ = n, as a dielectric does from inside)
        Rmax = float(np.max(mf.fresnel_conductor(_geometry(p)[2], p["eta"], p["k"])))
        if not Rmax < 1 - 1 / MAX_MEAN_BOUNCES:
            raise InputError("k", f"R(θ) = {Rmax:.9g} at the most grazing probe: paths of mean length "
                             f"1/(1 − R) above {MAX_MEAN_BOUNCES:g} bounces (infinite at R = 1)",
                             "raise k or eta, raise min_cos, or give max_depth >= 0")
    return p


def _geometry(p):
    """Probe directions whose chords have |cos θ| = c_j spread over [min_cos, 1]: a chord at distance h from the
    centre meets the wall at sin θ = h/R, and a ray from x₀ at angle β to x₀ has h = |x₀| sin β."""
    R, n = p["radius"], p["probes"]
    smax = np.sqrt(1 - p["min_cos"] ** 2)
    x0 = np.array([smax * R, 0.0, 0.0])
    c = np.linspace(p["min_cos"], 1.0, n)
    # min_cos = 1: every chord is a diameter (x₀ at the centre, β = 0)
    beta = np.arcsin(np.clip(np.sqrt(1 - c * c) / smax, 0, 1)) if smax > 0 else np.zeros(n)
    psi = np.linspace(0.3, 5.9, n)
    sign = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)  # both ways along the axis
    d = np.stack([sign * np.cos(beta), np.sin(beta) * np.cos(psi), np.sin(beta) * np.sin(psi)], 1)
    x = sphere_exit(x0, d, R)
    cos = np.abs(np.einsum("ij,ij->i", d, x / R))
    return x0, d, cos


def scene(**o) -> Scene:
    p = params(**o)
    x0, d, _ = _geometry(p)
    return Scene(name=NAME, sensor=Probe(rays=[RadianceProbe(tuple(x0), tuple(v)) for v in d]),
                 materials={"m": Material("mirror", albedo=1.0, params={"eta": p["eta"], "k": p["k"]})},
                 shapes=[Sphere(radius=p["radius"], orientation="inward", material="m",
                                emission=Emission(radiance=p["Le"]))],
                 integrator=Integrator(max_depth=p["max_depth"])).validate()


def expected(**o) -> np.ndarray:
    p = params(**o)
    _, _, cos = _geometry(p)
    Rf = mf.fresnel_conductor(cos, p["eta"], p["k"])
    k = p["max_depth"]
    v = p["Le"] / (1 - Rf) if k < 0 else p["Le"] * (1 - Rf ** (k + 1)) / (1 - Rf)
    return np.repeat(np.asarray(v)[None, :, None], 3, axis=2)
