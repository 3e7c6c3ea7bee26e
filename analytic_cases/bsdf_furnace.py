r"""Convex furnace for every BSDF of brdfs/: a sphere in a constant environment, probed orthographically.

Scene: a sphere of radius R with one BSDF of brdfs/ in a constant environment L_env; radiance probes travel
along −z (an orthographic view) at distances r_j from the axis, so each hits the sphere where the cosine to the
view is μ_j = √(1 − r_j²/R²); two more probes pass beside the sphere.

Closed form. A convex reflector cannot see itself: light leaving it has scattered exactly once, so the radiance
towards the viewer is L_env ∫ f(ω_i, ω_o) cos θ_i dω_i = a(μ) L_env, with a the directional albedo of the BSDF
at μ (Lambert: ρ; Oren–Nayar in Fujii's form: closed form; normalized Phong and the GGX/Beckmann conductors:
float64 quadrature of their twins, brdfs/<name>.py, whose node-doubling error is below 1e-6 — far under the
Monte Carlo error of the check). Probes beside the sphere see L_env. A lossless smooth dielectric (albedo 1,
any η) makes the sphere invisible: every probe sees L_env (the furnace argument with the η² radiance scaling
inside; with η = 1 trivially). Probe points, not pixel footprints, keep the closed form exact at every μ.
Source: the white furnace test (e.g. Heitz 2014 §5 for microfacet models; pbrt-v4's furnace tests).
"""

from __future__ import annotations

import functools

import numpy as np

import brdfs
from reference_renderer.errors import InputError
from reference_renderer.scene import Environment, Integrator, Material, Probe, RadianceProbe, Scene, Sphere

from ._params import Param, resolve

NAME = "bsdf_furnace"
PARAMETERS = {
    "bsdf": Param("conductor", str, "the BSDF of the sphere", choices=tuple(brdfs.MODELS)),
    "albedo": Param(0.8, float, "albedo (a tint for the conductor); 1 for the dielectric", 0.0, 1.0),
    "roughness": Param(0.5, float, "Oren–Nayar σ", 0.0, 1.0),
    "exponent": Param(20.0, float, "Phong exponent", 0.0, 10000.0),
    "alpha": Param(0.3, float, "microfacet roughness α", 1e-4, 1.0),
    "distribution": Param(0, int, "0 GGX, 1 Beckmann", 0, 1),
    "eta": Param(1.5, float, "index n (conductor) or η (dielectric)", 0.01, 10.0),
    "k": Param(0.0, float, "conductor extinction k", 0.0, 10.0),
    "L_env": Param(1.0, float, "environment radiance", 0.0, None, open_lo=True),
    "nee": Param(True, bool, "next-event estimation with MIS"),
    "probes": Param(24, int, "probes on the sphere", 2, 10000),
}


def params(**o) -> dict:
    p = resolve(NAME, PARAMETERS, o)
    if p["bsdf"] == "dielectric" and p["albedo"] != 1.0:
        raise InputError("albedo", "a dielectric furnace has a closed form only when lossless",
                         "set albedo=1 for the dielectric")
    if p["bsdf"] == "dielectric" and p["eta"] < 1.0:
        raise InputError("eta", f"{p['eta']} is below 1 for the dielectric", "give eta >= 1")
    return p


def material(p) -> Material:
    names = brdfs.get(p["bsdf"]).params
    return Material(p["bsdf"], albedo=p["albedo"], params={k: float(p[k]) for k in names})


def mus(p) -> np.ndarray:
    """μ_j from grazing (0.02) to normal incidence."""
    return np.linspace(0.02, 1.0, p["probes"])


def scene(**o) -> Scene:
    p = params(**o)
    R = 1.0
    r = R * np.sqrt(1 - mus(p) ** 2)
    xs = list(r) + [1.05 * R, 1.5 * R]
    return Scene(name=NAME,
                 sensor=Probe(rays=[RadianceProbe((float(x), 0.013, 3.0 * R), (0.0, 0.0, -1.0)) for x in xs]),
                 materials={"m": material(p)}, shapes=[Sphere(radius=R, material="m")],
                 environment=Environment(p["L_env"]),
                 integrator=Integrator(nee=p["nee"])).validate()


def albedo(p) -> np.ndarray:
    """a(μ_j) in float64 from the model's twin (exact μ of each probe, which sits at y = 0.013); cached, since
    the quadratures take a second or two."""
    return np.array(_albedo(tuple(sorted(p.items()))))


@functools.lru_cache(maxsize=64)
def _albedo(items: tuple) -> tuple:
    p = dict(items)
    model = brdfs.get(p["bsdf"])
    if p["bsdf"] in ("dielectric", "lambert"):  # lossless: invisible; Lambert: a(μ) = ρ
        return tuple(np.ones(p["probes"]) * (1.0 if p["bsdf"] == "dielectric" else p["albedo"]))
    m = material(p)
    packed = model.pack(m)
    r = np.sqrt(1 - mus(p) ** 2)
    mu = np.sqrt(np.maximum(0.0, 1 - r ** 2 - 0.013 ** 2))
    return tuple(float(np.asarray(model.twin.albedo(1.0, packed, float(x))).ravel()[0]) * p["albedo"] for x in mu)


def expected(**o) -> np.ndarray:
    p = params(**o)
    a = albedo(p) * p["L_env"]
    v = np.concatenate([a, [p["L_env"], p["L_env"]]])
    return np.repeat(v[None, :, None], 3, axis=2)
