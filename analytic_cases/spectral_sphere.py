r"""Spectral interior sphere: the interior-sphere furnace solved wavelength by wavelength.

Scene: the inward Lambertian sphere of ``interior_sphere`` (camera at the centre) whose emission L_e(λ) and
albedo ρ(λ) are spectra; the film records CIE XYZ (reference_renderer/spectra.py).

Closed form. Light of different wavelengths does not mix (no fluorescence), so the interior-sphere argument
holds at every λ separately: L(λ) = L_e(λ) + ρ(λ) L(λ), i.e.

    L(λ) = L_e(λ) / (1 − ρ(λ)),   truncated at k scattering events  L_k(λ) = L_e(λ)(1 − ρ(λ)^{k+1})/(1 − ρ(λ)),

for every pixel, and the film measures X = ∫ L(λ) x̄(λ) dλ / ∫ ȳ dλ (Y, Z alike) over [360, 830] nm. The
integral is evaluated in float64 by spectra.xyz_of: on each piece between the 1-nm CMF nodes and the spectra's
nodes the integrand is a polynomial (steps: L is piecewise constant; exact) or a smooth rational function
(8-point Gauss–Legendre, error < 1e-12 relative). Source: the interior sphere (Goral et al. 1984) per
wavelength; hero wavelength estimator: Wilkie et al. 2014.

The step albedo (``rho="step"``: ρ_hi below ``edge`` nm, ρ_lo above) is where a renderer that averages ρ over λ
before solving goes wrong: with ρ̄ = (1/470) ∫ ρ dλ it would predict L_e/(1 − ρ̄), with a very different Y
(``solution="averaged"`` gives that expectation, which the gate must reject). ``film="rgb"`` renders the same
scene with the spectra reduced to linear sRGB (the RGB-versus-spectral report row); its expected image is then the
spectral one converted to linear sRGB, which an RGB renderer does not reach in general (reported, not judged).
"""

from __future__ import annotations

import numpy as np

from reference_renderer import spectra
from reference_renderer.scene import Camera, Emission, Film, Integrator, Material, Scene, Sphere

from ._params import Param, resolve
from reference_renderer.errors import InputError

NAME = "spectral_sphere"
CHANNELS = (0, 1, 2)   # judged on X, Y and Z
TESSELLATION = "interior furnace: shape-independent closed form (the icosphere sent)"
# parameter values whose expected image is by design not the render's closed form (reported, not judged): the
# ρ-averaged solution, which the gate must reject, and the RGB film's sRGB reduction of the spectral answer
REPORTED_ONLY = {"solution": ("averaged",), "film": ("rgb",)}
PARAMETERS = {
    "rho": Param("step", str, "albedo spectrum", choices=("step", "constant", "checker")),
    "rho_hi": Param(0.9, float, "step: albedo below the edge (constant: the albedo)", 0.0, 1.0),
    "rho_lo": Param(0.1, float, "step: albedo above the edge", 0.0, 1.0),
    "edge": Param(550.0, float, "step: edge wavelength, nm", 360.0, 830.0),
    "patch": Param(0, int, "checker: ColorChecker patch index", 0, 23),
    "emission": Param("E", str, "emission spectrum (E: constant 1; D65, A: CIE illuminants at Y = 1)",
                      choices=("E", "D65", "A")),
    "max_depth": Param(-1, int, "scattering events, -1 = unbounded (needs rr)", -1, 100000),
    "nee": Param(False, bool, "next-event estimation with MIS"),
    "solution": Param("spectral", str, "expected image: the per-λ closed form or the ρ-averaged one",
                      choices=("spectral", "averaged")),
    "film": Param("spectral", str, "spectral (XYZ) or rgb film", choices=("spectral", "rgb")),
    "width": Param(16, int, "image width", 1, None),
    "height": Param(16, int, "image height", 1, None),
}


def params(**o) -> dict:
    p = resolve(NAME, PARAMETERS, o)
    if p["max_depth"] < 0 and p["rho"] != "checker":
        used = ("rho_hi", "rho_lo") if p["rho"] == "step" else ("rho_hi",)
        for k in used:
            if p[k] >= 1.0:   # L(λ) = L_e/(1 − ρ(λ)) diverges where ρ = 1, and such paths never end
                raise InputError(k, "albedo 1 with unbounded depth has no finite solution (L = L_e/(1 − ρ))",
                                 f"give {k} < 1, or max_depth >= 0")
    return p


def albedo(p) -> spectra.Spectrum:
    if p["rho"] == "step":
        return spectra.steps([p["edge"]], [p["rho_hi"], p["rho_lo"]])
    if p["rho"] == "checker":
        return spectra.colorchecker(p["patch"])
    return spectra.constant(p["rho_hi"])


def emission(p) -> spectra.Spectrum:
    return spectra.constant(1.0) if p["emission"] == "E" else spectra.illuminant(p["emission"])


def scene(**o) -> Scene:
    p = params(**o)
    return Scene(name=NAME,
                 sensor=Camera(type="perspective", position=(0, 0, 0), look_at=(0, 0, -1), up=(0, 1, 0), fov=90.0,
                               width=p["width"], height=p["height"]),
                 materials={"wall": Material("lambert", albedo=albedo(p))},
                 shapes=[Sphere(radius=1.0, orientation="inward", material="wall",
                                emission=Emission(radiance=emission(p)))],
                 integrator=Integrator(max_depth=p["max_depth"], nee=p["nee"]),
                 film=Film(mode=p["film"])).validate()


def series(rho, k: int):
    """Σ_{j≤k} ρ^j = (1 − ρ^{k+1})/(1 − ρ) (k = −1: 1/(1 − ρ)), elementwise, float64."""
    rho = np.asarray(rho, np.float64)
    if k < 0:
        return 1.0 / (1.0 - rho)
    return np.where(rho == 1.0, k + 1.0, -np.expm1((k + 1) * np.log(np.maximum(rho, 1e-300))) / (1.0 - rho))


def expected_xyz(**o) -> np.ndarray:
    p = params(**o)
    rho, le = albedo(p), emission(p)
    bp = np.concatenate([rho.breakpoints(), le.breakpoints()])
    if p["solution"] == "averaged":
        rbar = float(spectra.integrate(rho, rho.breakpoints()) / spectra.LAMBDA_RANGE)
        return spectra.xyz_of(lambda l: le(l) * series(rbar, p["max_depth"]), bp)
    return spectra.xyz_of(lambda l: le(l) * series(rho(l), p["max_depth"]), bp)


def expected(**o) -> np.ndarray:
    p = params(**o)
    v = expected_xyz(**o)
    if p["film"] == "rgb":
        v = spectra.xyz_to_linear_srgb(v)
    return np.broadcast_to(v, (p["height"], p["width"], 3)).astype(np.float64)


def expected_reduced(reduce, **o) -> np.ndarray:
    """The closed form of a renderer that reduces the spectra to three channels before transport (an RGB
    renderer's rule, ``reduce(spectrum, "reflectance" | "emission")`` → 3-vector): channels do not mix either, so
    per channel c, L_c = L_e,c Σ_{j≤k} ρ_c^j = L_e,c (1 − ρ_c^{k+1})/(1 − ρ_c). ``solution`` and ``film`` do not
    enter (they choose our tracer's expectation); (height, width, 3) in the renderer's channels."""
    p = params(**o)
    rho = np.asarray(reduce(albedo(p), "reflectance"), np.float64)
    le = np.asarray(reduce(emission(p), "emission"), np.float64)
    v = le * series(rho, p["max_depth"])
    return np.broadcast_to(v, (p["height"], p["width"], 3)).astype(np.float64)
