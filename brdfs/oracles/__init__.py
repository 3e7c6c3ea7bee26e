r"""Oracles that do not share a model's code: reference values of every BSDF's directional albedo
a(μ) = ∫ f(ω_i, ω_o) |cos θ_i| dω_i (cos θ_o = μ; μ < 0 from inside a transmitting model), each from a closed
form of the literature or frozen from an independent computation, with its error bound.

Why. Every expected value of the gate's BSDF furnaces and of the BRDF suite comes from a model's float64 twin
(brdfs/<name>.py). An error made alike in the kernel and the twin — a parameter read in the wrong unit, a
factor dropped from both — moves the render and its expected value together, and every comparison of the two
passes. The values here are derived without the twin or the kernel; `judge` compares the twin to them, and the
gate's furnaces then compare the kernel to the twin. A kernel and twin that agree with each other but not with
the definition fail here.

The check is deterministic: float64 arithmetic of the twin against fixed numbers, passing when
|a_twin − a_oracle| ≤ bound + twin_error (the oracle's bound and the twin's own stated error). It has no
false-alarm probability and no α (docs/statistics.md): it fails only when the twin and the oracle differ by more
than both of their stated errors together.

Closed forms (computed here at import, in float64, rounding error < 1e-15):

* Lambert: a(μ) = ρ (∫ ρ/π cos θ dω = ρ).
* Oren–Nayar, Fujii's form: at normal incidence s = ω_i·ω_o − cos θ_i cos θ_o = 0 for every ω_i (ω_o is the
  normal), so f = ρA and a(1) = πρA = πρ/(π + (π/2 − 2/3)σ), σ in radians (Fujii 2012).
* Normalized Phong: at normal incidence the lobe is centred on the normal and lies wholly above the horizon:
  a(1) = ∫ (n + 2)/(2π) cosⁿθ cos θ dω = (n + 2)/(2π) · 2π/(n + 2) = 1 (Lewis 1994).
* Fresnel (Born & Wolf §1.5, §14.2): normal incidence R₀ = ((n − 1)² + k²)/((n + 1)² + k²) (a dielectric:
  k = 0); at Brewster's angle tan θ_B = η the p-polarized reflectance vanishes and θ_i + θ_t = π/2, so
  R_s = sin²(θ_i − θ_t) = cos²2θ_B = ((η² − 1)/(η² + 1))² and the unpolarized R = R_s/2; from the denser side
  beyond the critical angle sin θ_c = 1/η every ray is reflected, R = 1. A conductor's R at other angles in
  the real a², b² form (`fresnel_conductor_real`), not the twins' complex form.
  The mirror's albedo is ρR(μ); the smooth dielectric's radiance albedo R + (1 − R)/η'² (η' the index of
  ω_i's side over ω_o's: 1/η² from outside, η² from inside; Veach 1997 §5.2).
* Smooth limits of the microfacet models: as α → 0 the GGX or Beckmann lobe tends to the mirror and its
  albedo to R(μ) (conductor) or R + (1 − R)/η'² (rough dielectric); at α = 1e-4 (conductor) or 1e-3 (rough
  dielectric) and μ = 1 the shadowing term 1 − G₂ is O(α²) and D's spread moves F by O(α²): bound 1e-5.
* Kulla–Conty with F ≡ 1 (n = k = 0) and ρ = 1: the compensation lobe adds exactly the energy the single-
  scattering lobe misses, a(μ) = E(μ) + (1 − E(μ)) = 1 at every μ (Kulla & Conty 2017). The twin holds
  1 − E(μ) as a 32-node table linear in μ; its stated error is the table bound (compensated_conductor.py),
  below 2e-3 at α ≤ 1 (twin_error).
* The rough dielectric at η = 1 is no interface: every ray passes, a(μ) = 1.

Frozen from an independent computation (brdfs/oracles/derive.py, `python -m brdfs.oracles.derive`): the
directional albedos of Oren–Nayar (σ = 0.5, 1 rad), normalized Phong (n = 20), a GGX conductor (α = 0.5,
n = 0.2, k = 3), a Beckmann one (α = 0.3) and the GGX rough dielectric from outside (α = 0.5, η = 1.5: reflection
plus refraction) at μ where no closed form exists, by a Gauss–Legendre product rule over ω_i of the published
definitions written out again there; error bound 10× the difference between N = 200 and N = 400 nodes per piece
and axis, floored at 1e-12 and rounded up to a power of ten: 1e-11 for every value but the rough dielectric at
μ = 0.5 (1e-7). The twins agree with them to within 1e-13 (the rough dielectric at μ = 0.5: 5e-9).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from reference_renderer import bsdfs, fields
from reference_renderer.scene import Material



def fresnel_conductor_real(cos_i, n, k):
    """Unpolarized reflectance of a conductor n + ik from vacuum in real arithmetic (Born & Wolf §14.2;
    the a², b² form): a² + b² = √((n² − k² − sin²θ)² + 4n²k²), a² = (a² + b² + n² − k² − sin²θ)/2,
    R_s = (a² + b² − 2a cos θ + cos²θ)/(a² + b² + 2a cos θ + cos²θ),
    R_p = R_s (a² + b² − 2a sin θ tan θ + sin²θ tan²θ)/(a² + b² + 2a sin θ tan θ + sin²θ tan²θ)."""
    c = np.asarray(cos_i, np.float64)
    s2 = 1 - c * c
    t0 = n * n - k * k - s2
    ab = np.sqrt(t0 * t0 + 4 * n * n * k * k)
    a = np.sqrt(np.maximum(0.0, (ab + t0) / 2))
    rs = (ab - 2 * a * c + c * c) / (ab + 2 * a * c + c * c)
    st = s2 / np.where(c > 0, c, 1.0)   # sin θ tan θ
    rp = rs * (ab - 2 * a * st + st * st) / (ab + 2 * a * st + st * st)
    return (rs + rp) / 2


@dataclass(frozen=True)
class Oracle:
    model: str
    params: dict          # the model's parameters in their SI unit (σ in radians)
    mu: float             # cos θ_o; negative: from inside (transmitting models)
    value: float          # a(μ) for the material's albedo ``rho``
    bound: float          # the oracle's own error bound
    source: str
    rho: float = 1.0
    # the twin's stated error at this point: its quadrature or table bound; by default 1e-9, far above the
    # float64 rounding of a twin in closed form (1e-15) and Phong's stated quadrature error (1e-12)
    twin_error: float = 1e-9


def _R0(n, k=0.0):
    return ((n - 1) ** 2 + k * k) / ((n + 1) ** 2 + k * k)


def _brewster(eta):
    return 0.5 * ((eta * eta - 1) / (eta * eta + 1)) ** 2


def _on_normal(sigma):
    return math.pi / (math.pi + (math.pi / 2 - 2 / 3) * sigma)


MF_ERR = 1e-6       # the microfacet twins' stated quadrature error (brdfs/microfacet.py ERROR_BOUND)
SMOOTH = 1e-5       # the smooth limit's bound at α ≤ 1e-3, μ = 1 (module docstring)
QUAD = "brdfs/oracles/derive.py: Gauss–Legendre over ω_i of the published definition"
ETA = 1.5
MU_B = math.cos(math.atan(ETA))   # Brewster's angle from outside
METAL = {"eta": 0.2, "k": 3.0}

ORACLES = [
    Oracle("lambert", {}, 1.0, 0.6, 1e-15, "∫ ρ/π cos θ dω = ρ", rho=0.6),
    Oracle("lambert", {}, 0.2, 0.6, 1e-15, "∫ ρ/π cos θ dω = ρ", rho=0.6),
    Oracle("oren_nayar", {"roughness": 1.0}, 1.0, _on_normal(1.0), 1e-15, "Fujii 2012 at normal incidence: πA"),
    Oracle("oren_nayar", {"roughness": 0.5}, 1.0, _on_normal(0.5), 1e-15, "Fujii 2012 at normal incidence: πA"),
    Oracle("oren_nayar", {"roughness": 1.0}, 0.2, 0.9472107937604337, 1e-11, QUAD),
    Oracle("oren_nayar", {"roughness": 1.0}, 0.5, 0.865319548261153, 1e-11, QUAD),
    Oracle("oren_nayar", {"roughness": 1.0}, 0.9, 0.7842204275262181, 1e-11, QUAD),
    Oracle("oren_nayar", {"roughness": 0.5}, 0.5, 0.9241886975456186, 1e-11, QUAD),
    Oracle("phong", {"exponent": 20.0}, 1.0, 1.0, 1e-15, "Lewis 1994: the lobe about the normal, (n+2)/(2π) "
           "normalised"),
    Oracle("phong", {"exponent": 1000.0}, 1.0, 1.0, 1e-15, "Lewis 1994 (as above)"),
    Oracle("phong", {"exponent": 20.0}, 0.5, 0.5005094979877779, 1e-11, QUAD),
    Oracle("phong", {"exponent": 20.0}, 0.1, 0.14677831899210603, 1e-11, QUAD),
    Oracle("conductor", {"alpha": 0.5, "distribution": 0, **METAL}, 0.3, 0.6863686748584655, 1e-11, QUAD,
           twin_error=MF_ERR),
    Oracle("conductor", {"alpha": 0.5, "distribution": 0, **METAL}, 0.7, 0.6295908844051868, 1e-11, QUAD,
           twin_error=MF_ERR),
    Oracle("conductor", {"alpha": 0.5, "distribution": 0, **METAL}, 1.0, 0.6349660094193208, 1e-11, QUAD,
           twin_error=MF_ERR),
    Oracle("conductor", {"alpha": 0.3, "distribution": 1, **METAL}, 0.4, 0.8339865946375123, 1e-11, QUAD,
           twin_error=MF_ERR),
    Oracle("conductor", {"alpha": 0.3, "distribution": 1, **METAL}, 1.0, 0.9230375140254327, 1e-11, QUAD,
           twin_error=MF_ERR),
    Oracle("conductor", {"alpha": 1e-4, "distribution": 0, **METAL}, 1.0, _R0(0.2, 3.0), SMOOTH,
           "smooth limit of GGX: R₀ = ((n−1)²+k²)/((n+1)²+k²)", twin_error=MF_ERR),
    Oracle("conductor", {"alpha": 1e-4, "distribution": 1, "eta": 1.5, "k": 0.0}, 1.0, _R0(1.5), SMOOTH,
           "smooth limit of Beckmann: R₀ = ((η−1)/(η+1))²", twin_error=MF_ERR),
    Oracle("mirror", METAL, 1.0, _R0(0.2, 3.0), 1e-15, "R₀ = ((n−1)²+k²)/((n+1)²+k²)"),
    Oracle("mirror", METAL, 0.5, float(fresnel_conductor_real(0.5, 0.2, 3.0)), 1e-14,
           "Born & Wolf §14.2, the real a², b² form"),
    Oracle("mirror", {"eta": ETA, "k": 0.0}, MU_B, _brewster(ETA), 1e-14,
           "Brewster: R_p = 0, R = R_s/2 = ½((η²−1)/(η²+1))²"),
    Oracle("dielectric", {"eta": ETA}, 1.0, _R0(ETA) + (1 - _R0(ETA)) / ETA ** 2, 1e-15,
           "R₀ + (1 − R₀)/η²"),
    Oracle("dielectric", {"eta": ETA}, MU_B, _brewster(ETA) + (1 - _brewster(ETA)) / ETA ** 2, 1e-14,
           "Brewster's R + (1 − R)/η²"),
    Oracle("dielectric", {"eta": ETA}, -1.0, _R0(ETA) + (1 - _R0(ETA)) * ETA ** 2, 1e-14,
           "from inside at normal incidence: R₀ + (1 − R₀)η²"),
    Oracle("dielectric", {"eta": ETA}, -0.5, 1.0, 1e-15,
           "from inside beyond the critical angle (sin θ_c = 1/η): total internal reflection"),
    Oracle("rough_dielectric", {"alpha": 1e-3, "eta": ETA}, 1.0, _R0(ETA) + (1 - _R0(ETA)) / ETA ** 2, SMOOTH,
           "smooth limit: R₀ + (1 − R₀)/η²", twin_error=MF_ERR),
    Oracle("rough_dielectric", {"alpha": 1e-3, "eta": ETA}, -1.0, _R0(ETA) + (1 - _R0(ETA)) * ETA ** 2,
           SMOOTH, "smooth limit from inside: R₀ + (1 − R₀)η²", twin_error=MF_ERR),
    Oracle("rough_dielectric", {"alpha": 0.5, "eta": ETA}, 0.5, 0.421133535159276, 1e-7, QUAD, twin_error=MF_ERR),
    Oracle("rough_dielectric", {"alpha": 0.5, "eta": ETA}, 1.0, 0.44592219277550604, 1e-11, QUAD,
           twin_error=MF_ERR),
    Oracle("rough_dielectric", {"alpha": 0.3, "eta": 1.0}, 0.6, 1.0, 1e-15, "η = 1: no interface"),
    Oracle("compensated_conductor", {"alpha": 1.0, "eta": 0.0, "k": 0.0}, 1.0, 1.0, 1e-15,
           "Kulla & Conty 2017 with F ≡ 1: E + (1 − E) = 1", twin_error=2e-3),
    Oracle("compensated_conductor", {"alpha": 1.0, "eta": 0.0, "k": 0.0}, 0.3, 1.0, 1e-15,
           "Kulla & Conty 2017 with F ≡ 1: E + (1 − E) = 1", twin_error=2e-3),
]


def _material(o: Oracle, model) -> Material:
    """The oracle's material, each parameter converted from its SI unit to the model's declared unit."""
    params = {}
    for name, v in o.params.items():
        unit = getattr(model.specs[name], "unit", "1")
        params[name] = fields.convert(v, fields.si_unit(unit), unit)
    return Material(o.model, albedo=o.rho, params=params)


def twin_value(o: Oracle) -> float:
    """The registered twin's a(μ) at the oracle's point (the registry's twin: a planted twin is what it sees)."""
    model = bsdfs.get(o.model)
    packed = model.pack(_material(o, model))
    return float(np.ravel(model.twin.albedo(o.rho, packed, o.mu))[0])


def judge(models=None) -> dict:
    """Every oracle of the registered models (or of ``models``) against its twin: a row per oracle (the twin's
    value, the oracle's, the difference and the tolerance bound + twin_error) and the verdict, passed when every
    row is within its tolerance and the values are finite. Rows for models not registered are skipped."""
    t0 = time.perf_counter()
    names = set(bsdfs.names()) if models is None else set(models)
    rows = []
    for o in ORACLES:
        if o.model not in names:
            continue
        got = twin_value(o)
        tol = o.bound + o.twin_error
        ok = bool(np.isfinite(got) and abs(got - o.value) <= tol)
        rows.append({"model": o.model, "params": dict(o.params), "mu": o.mu, "rho": o.rho, "oracle": o.value,
                     "twin": got, "diff": got - o.value, "tolerance": tol, "passed": ok, "source": o.source})
    failed = [r for r in rows if not r["passed"]]
    return {"name": "bsdf_oracles", "rows": rows, "passed": not failed, "verdict": "disagrees" if failed else
            "agrees", "failed_models": sorted({r["model"] for r in failed}), "seconds": time.perf_counter() - t0}


def describe(rep: dict) -> str:
    """One line for the console and the reports."""
    n = len(rep["rows"])
    if rep["passed"]:
        return (f"BSDF oracles: every twin agrees with its {n} reference values within their stated errors "
                f"(deterministic; {rep['seconds']:.1f} s)")
    worst = max((r for r in rep["rows"] if not r["passed"]), key=lambda r: abs(r["diff"]) / r["tolerance"])
    return (f"BSDF oracles: FAIL — the twin of {', '.join(rep['failed_models'])} disagrees with the definition: "
            f"{worst['model']} {worst['params']} at mu = {worst['mu']:g}: a = {worst['twin']:.6g}, reference "
            f"{worst['oracle']:.6g} ± {worst['tolerance']:.1g} ({worst['source']})")


def results(models=None) -> list:
    """The oracle check as the BRDF suite's properties (fredholm brdfs): one deterministic `oracle` result per
    model that has oracles (p_value None: decided here, outside the suite's Holm–Šidák family), its statistic the
    largest |a_twin − a_oracle| / tolerance (pass ≤ 1)."""
    from ..properties import Result

    rep = judge(models)
    out = []
    for name in dict.fromkeys(r["model"] for r in rep["rows"]):
        rows = [r for r in rep["rows"] if r["model"] == name]
        worst = max(rows, key=lambda r: abs(r["diff"]) / r["tolerance"] if np.isfinite(r["diff"]) else np.inf)
        stat = abs(worst["diff"]) / worst["tolerance"]
        out.append(Result(name, {}, "oracle", all(r["passed"] for r in rows), float(stat),
                          worst=f"{worst['params']} at mu = {worst['mu']:g}: twin {worst['twin']:.10g}, reference "
                                f"{worst['oracle']:.10g} ({worst['source']})", detail={"oracles": len(rows)}))
    return out
