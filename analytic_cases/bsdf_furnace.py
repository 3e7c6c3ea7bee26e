r"""Convex furnace for every BSDF of brdfs/: a sphere in a constant environment, probed orthographically.

Scene: a sphere of radius R with one BSDF of brdfs/ in a constant environment L_env; radiance probes travel
along −z (an orthographic view) at distances r_j from the axis, so each hits the sphere where the cosine to the
view is μ_j = √(1 − r_j²/R²); two more probes pass beside the sphere.

Closed form. A convex reflector cannot see itself: light leaving it has scattered exactly once, so the radiance
towards the viewer is L_env ∫ f(ω_i, ω_o) cos θ_i dω_i = a(μ) L_env, with a the directional albedo of the BSDF
at μ (Lambert: ρ; Oren–Nayar in Fujii's form: closed form; normalized Phong and the GGX/Beckmann conductors:
float64 quadrature of their twins, brdfs/<name>.py, with error below 1e-6 at every μ — Gauss–Legendre on
pieces split at the integrands' kinks, checked against an adaptive reference at μ = 1, near 1 and grazing in
tests/test_quadrature.py; far under the Monte Carlo error of the check). Probes beside the sphere see L_env.
A lossless smooth dielectric (albedo 1, any η) makes the sphere invisible: every probe sees L_env (the
furnace argument with the η² radiance scaling inside; with η = 1 trivially). Probe points, not pixel footprints, keep the closed form exact at every μ.
Probe cameras (an outside renderer that renders cameras only, fredholm/adapters/probe_cameras.py: each probe a
tiny orthographic camera over the triangle mesh sent). On a flat facet the leaving radiance is the same at every
point (one normal, one view direction: a(μ_f) L_env) and the front faces' projections tile the silhouette without
overlap, so a probe reading the box mean over its square footprint expects Σ_f c_f a(μ_f) L_env + (1 − Σ_f c_f)
L_env, with c_f the exact fraction of the square that face f covers (`expected_probe_cameras`).
Source: the white furnace test (e.g. Heitz 2014 §5 for microfacet models; pbrt-v4's furnace tests).

The Kulla–Conty compensated conductor is a reflector like the others: a(μ) = ρE_F(μ) + F_ms M(μ) from its twin
(the quadrature E_F of the single-scattering lobe with Fresnel plus the compensation lobe's exact albedo); with
n = k = 0 (F ≡ 1) and ρ = 1 that is 1 to within the table bound, and the sphere nearly vanishes.

Transmitting models, ``geometry="disk"``: a rough dielectric (or any BSDF) on a disk of radius R in the plane
z = 0, normal +z, probed at its centre from above (cos θ_o = μ_j) and from below (cos θ_o = −μ_j). A plane
cannot see itself, so both the reflected and the refracted ray leave to the environment after one scattering
event: the probe sees a(μ) L_env, with a the radiance albedo ∫ f(ω_i, ω_o)|cos θ_i| dω_i over the whole sphere
(rough_dielectric.albedo: reflection plus refraction with its 1/e² radiance scaling, so a(−μ) can exceed 1 by
up to η²; float64 quadrature over microfacet normals split at the lobes' kinks — the horizons and total internal
reflection, where F has a square-root kink — with error below 1e-6). On the sphere a
rough dielectric is only exact at η = 1 (the pass-through: invisible); for η ≠ 1 the interior sees itself.

Parameters: the case's own (`OWN`: bsdf, albedo, L_env, nee, probes, geometry) and those of every registered
model, read from the models' declarations (`model_parameters`), so a model added to the registry is a choice of
``bsdf`` with its parameters and no edit here; each model checks its own ranges.
"""

from __future__ import annotations

import functools

import numpy as np

from reference_renderer import bsdfs
from reference_renderer.errors import InputError
from reference_renderer.scene import Disk, Environment, Integrator, Material, Probe, RadianceProbe, Scene, Sphere

from ._params import Param, resolve

NAME = "bsdf_furnace"
# the case's own parameters; each registered model's parameters join them (`parameters`)
OWN = {
    "bsdf": None,   # a choice of the registered models, filled in by `parameters`
    "albedo": Param(0.8, float, "albedo (a tint for the conductor); 1 for the dielectric", 0.0, 1.0),
    "L_env": Param(1.0, float, "environment radiance", 0.0, None, open_lo=True),
    "nee": Param(True, bool, "next-event estimation with MIS"),
    "probes": Param(24, int, "probes on the sphere (on each side of the disk)", 2, 10000),
    "geometry": Param("sphere", str, "sphere (convex reflector) or disk (a plane: transmission too)",
                      choices=("sphere", "disk")),
}
# what a choice needs of the other parameters to be a valid scene (the rows of `fredholm coverage`)
CHOICE_COMPANIONS = {("bsdf", "dielectric"): {"albedo": 1.0},
                     ("bsdf", "rough_dielectric"): {"geometry": "disk", "albedo": 1.0},
                     ("geometry", "disk"): {"bsdf": "rough_dielectric", "albedo": 1.0}}
PROBE_CAMERAS = ("convex furnace of one BSDF: a(mu) L_env at the mu of each facet under the probe's footprint, "
                 "weighted by its exact covered fraction (L_env beside the mesh)")
# parameter values whose expected() takes seconds (a float64 quadrature of the twin per probe): the parameter-
# extremes test renders them in its slow part
EXPENSIVE = {"bsdf": ("phong", "compensated_conductor")}
DEFAULT_BSDF = "conductor"


def model_parameters() -> dict[str, Param]:
    """Every parameter of every registered BSDF model (reference_renderer.bsdfs), once, from the models' own
    declarations (the twins' PARAMS, brdfs/_params.Spec): the default is that of the first model, in type-id
    order, that declares the name; the range the hull of the models' ranges (each model's own range is checked
    by `params` through the model's check); the doc each model's meaning, with the models it belongs to."""
    found: dict[str, list] = {}
    for m in bsdfs.models():
        for name, spec in m.specs.items():
            found.setdefault(name, []).append((m.name, spec))
    out = {}
    for name, declared in found.items():
        first = declared[0][1]
        los = [min(s.choices) if s.choices else s.lo for _, s in declared]
        his = [max(s.choices) if s.choices else s.hi for _, s in declared]
        docs: dict[str, list[str]] = {}
        for model, spec in declared:   # the declared unit with the meaning (brdfs/_params.Spec.unit)
            unit = getattr(spec, "unit", "1")
            docs.setdefault(spec.doc + (f", in {unit}" if unit != "1" else ""), []).append(model)
        doc = "; ".join(f"{d} ({', '.join(ms)})" for d, ms in docs.items())
        out[name] = Param(first.kind(first.default), first.kind, doc, first.kind(min(los)), first.kind(max(his)))
    return out


def parameters() -> dict[str, Param]:
    """PARAMETERS: the case's own and every registered model's (`model_parameters`), read from the registry
    each time, so that a model registered later (reference_renderer.bsdfs.register) is a choice of ``bsdf``."""
    own = dict(OWN, bsdf=Param(DEFAULT_BSDF, str, "the BSDF of the sphere", choices=bsdfs.names()))
    models = model_parameters()
    return {k: own[k] for k in ("bsdf", "albedo")} | models | {k: v for k, v in own.items() if k not in models}


def __getattr__(name: str):
    if name == "PARAMETERS":
        return parameters()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def params(**o) -> dict:
    p = resolve(NAME, parameters(), o)
    model = bsdfs.get(p["bsdf"], "bsdf")
    try:   # the model's own ranges (the union's are their hull): one line naming the parameter
        model.check(material(p), "bsdf_furnace")
    except InputError as e:
        raise InputError(e.field.rpartition(".")[2], f"{e.problem} (bsdf={p['bsdf']})", e.fix) from None
    if p["bsdf"] == "dielectric" and p["albedo"] != 1.0:
        raise InputError("albedo", "a dielectric furnace has a closed form only when lossless",
                         "set albedo=1 for the dielectric")
    if p["bsdf"] == "rough_dielectric" and p["geometry"] == "sphere" and (p["eta"] != 1.0 or p["albedo"] != 1.0):
        raise InputError("geometry", "a rough dielectric sphere has a closed form only at eta = 1, albedo = 1",
                         "use geometry=disk, or eta=1 and albedo=1")
    if p["geometry"] == "disk" and p["bsdf"] == "dielectric":
        raise InputError("geometry", "the smooth dielectric's furnace is the sphere", "use geometry=sphere")
    if p["geometry"] == "disk" and not transmissive(p["bsdf"]):
        # the probes below the disk need a(−μ) over the whole sphere, which only the transmitting twins give;
        # the tracer shades a reflector's back face as its front, where the twins' a(−μ) does not apply
        raise InputError("geometry", f"the disk furnace is for the transmitting models, not {p['bsdf']}",
                         "use geometry=sphere, or bsdf=rough_dielectric")
    return p


def transmissive(name: str) -> bool:
    """Is the model one whose twin gives a(−μ) over the whole sphere (its ``TRANSMISSIVE = True``), the disk
    furnace's models?"""
    return bool(getattr(bsdfs.get(name, "bsdf").twin, "TRANSMISSIVE", False))


def material(p) -> Material:
    names = bsdfs.get(p["bsdf"], "bsdf").params
    return Material(p["bsdf"], albedo=p["albedo"], params={k: float(p[k]) for k in names})


def mus(p) -> np.ndarray:
    """μ_j from grazing (0.02) to normal incidence."""
    return np.linspace(0.02, 1.0, p["probes"])


def scene(**o) -> Scene:
    p = params(**o)
    R = 1.0
    if p["geometry"] == "disk":
        probes = []
        for side in (1.0, -1.0):
            for m in mus(p):
                wo = np.array([np.sqrt(1 - m * m), 0.0, side * m])
                target = np.array([0.0, 0.013, 0.0])
                probes.append(RadianceProbe(tuple(float(x) for x in target + 3.0 * R * wo),
                                            tuple(float(x) for x in -wo)))
        return Scene(name=NAME, sensor=Probe(rays=probes), materials={"m": material(p)},
                     shapes=[Disk(radius=R, material="m")], environment=Environment(p["L_env"]),
                     integrator=Integrator(nee=p["nee"])).validate()
    r = R * np.sqrt(1 - mus(p) ** 2)
    xs = list(r) + [1.05 * R, 1.5 * R]
    return Scene(name=NAME,
                 sensor=Probe(rays=[RadianceProbe((float(x), 0.013, 3.0 * R), (0.0, 0.0, -1.0)) for x in xs]),
                 materials={"m": material(p)}, shapes=[Sphere(radius=R, material="m")],
                 environment=Environment(p["L_env"]),
                 integrator=Integrator(nee=p["nee"])).validate()


def albedo(p) -> np.ndarray:
    """a(μ_j) in float64 from the model's twin (exact μ of each probe, which sits at y = 0.013), error < 1e-6;
    cached, since the quadratures take a fraction of a second; keyed by the twin module too, so that a twin the
    registry serves in its place (a planted mutant: reference_renderer/mutants.py) is evaluated afresh."""
    twin = bsdfs.get(p["bsdf"], "bsdf").twin
    return np.array(_albedo(tuple(sorted((k, v) for k, v in p.items() if k not in ("nee", "L_env"))), twin))


@functools.lru_cache(maxsize=64)
def _albedo(items: tuple, twin) -> tuple:
    p = dict(items)
    model = bsdfs.get(p["bsdf"])
    m = material(p)
    packed = model.pack(m)
    if p["geometry"] == "disk":   # exact μ_j on both sides (the probes aim at the disk's point (0, 0.013, 0))
        return tuple(float(np.asarray(model.twin.albedo(1.0, packed, float(s * x))).ravel()[0]) * p["albedo"]
                     for s in (1.0, -1.0) for x in mus(p))
    if p["bsdf"] in ("dielectric", "lambert") or (p["bsdf"] == "rough_dielectric" and p["eta"] == 1.0):
        # lossless: invisible (the rough dielectric at η = 1 is the pass-through); Lambert: a(μ) = ρ
        return tuple(np.ones(p["probes"]) * (p["albedo"] if p["bsdf"] == "lambert" else 1.0))
    r = np.sqrt(1 - mus(p) ** 2)
    mu = np.sqrt(np.maximum(0.0, 1 - r ** 2 - 0.013 ** 2))
    if p["bsdf"] == "compensated_conductor":   # the tint enters F_ms non-linearly: the twin takes it
        return tuple(float(np.asarray(model.twin.albedo(p["albedo"], packed, float(x))).ravel()[0]) for x in mu)
    return tuple(float(np.asarray(model.twin.albedo(1.0, packed, float(x))).ravel()[0]) * p["albedo"] for x in mu)


def expected(**o) -> np.ndarray:
    p = params(**o)
    a = albedo(p) * p["L_env"]
    v = a if p["geometry"] == "disk" else np.concatenate([a, [p["L_env"], p["L_env"]]])
    return np.repeat(v[None, :, None], 3, axis=2)


def expected_probe_cameras(views, albedo, env) -> np.ndarray:
    """Σ_f c_f a(μ_f) env + (1 − Σ_f c_f) env per probe view, with a(μ) = `albedo(μ)`, the renderer's own
    directional albedo (3 channels); a footprint inside the silhouette (covered fractions summing to 1 up to
    rounding, 1e-15) normalised by their sum; (1, N, 3)."""
    out = []
    for view in views:
        covered = view.covered
        full = abs(covered - 1.0) < 1e-12
        mix = sum(c * np.asarray(albedo(mu), np.float64) for _, c, mu in view.faces)
        out.append(env * (mix / covered if full else (1.0 - covered) + mix))
    return np.asarray(out, np.float64)[None]
