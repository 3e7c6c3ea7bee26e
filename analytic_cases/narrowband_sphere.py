r"""Narrow-band emitter in the interior sphere: a box line of a few nm (down to 1 nm, up to the range ends).

Scene: the inward Lambertian sphere of ``interior_sphere`` (camera at the centre), constant albedo ρ, emitting
the box line L_e(λ) = L_0 on [c − w/2, c + w/2) and 0 elsewhere; the film records CIE XYZ.

Closed form. Per wavelength L(λ) = L_e(λ)/(1 − ρ) (``spectral_sphere``), so

    X = L_0/(1 − ρ) · ∫_{max(360, c−w/2)}^{min(830, c+w/2)} x̄(λ) dλ / ∫ ȳ dλ     (Y, Z alike),

integrated exactly in float64 (x̄ is linear between its 1-nm nodes). The line is represented exactly on the
device (its four nodes, kernels/spectrum.cl), so the answer carries no resampling error at any width; with
hero wavelengths each path hits the line with probability 4w/470, hence the variance grows as 1/w (the price
of uniform λ sampling, stated in each check's power column). ``center`` = 360.5 or 829.5 with ``width`` = 1
puts the line at the very ends of the range (λ = 360 and 830 nm are sampled and evaluated without NaN/Inf).
"""

from __future__ import annotations

import numpy as np

from reference_renderer import spectra
from reference_renderer.scene import Camera, Emission, Integrator, Material, Scene, Sphere

from ._params import Param, resolve

NAME = "narrowband_sphere"
CHANNELS = (0, 1, 2)
TESSELLATION = "interior furnace: shape-independent closed form (the icosphere sent)"
PARAMETERS = {
    "center": Param(550.0, float, "line centre, nm", 360.0, 830.0),
    "width_nm": Param(3.0, float, "line width, nm", 0.0, 470.0, open_lo=True),
    "L0": Param(1.0, float, "radiance in the line", 0.0, None),
    "rho": Param(0.5, float, "constant albedo ρ", 0.0, 0.999),
    "nee": Param(False, bool, "next-event estimation with MIS"),
    "width": Param(16, int, "image width", 1, None),
    "height": Param(16, int, "image height", 1, None),
}


def params(**o) -> dict:
    return resolve(NAME, PARAMETERS, o)


def scene(**o) -> Scene:
    p = params(**o)
    return Scene(name=NAME,
                 sensor=Camera(type="perspective", position=(0, 0, 0), look_at=(0, 0, -1), up=(0, 1, 0), fov=90.0,
                               width=p["width"], height=p["height"]),
                 materials={"wall": Material("lambert", albedo=spectra.constant(p["rho"]))},
                 shapes=[Sphere(radius=1.0, orientation="inward", material="wall",
                                emission=Emission(radiance=spectra.line(p["center"], p["width_nm"], p["L0"])))],
                 integrator=Integrator(nee=p["nee"])).validate()


def expected(**o) -> np.ndarray:
    p = params(**o)
    le = spectra.line(p["center"], p["width_nm"], p["L0"])
    v = spectra.xyz_of(lambda l: le(l) / (1.0 - p["rho"]), le.breakpoints())
    return np.broadcast_to(v, (p["height"], p["width"], 3)).astype(np.float64)


def expected_reduced(reduce, **o) -> np.ndarray:
    """The closed form for a renderer that reduces the spectra to three channels first (``reduce(spectrum,
    "reflectance" | "emission")`` → 3-vector): per channel L_c = L_e,c/(1 − ρ_c); (height, width, 3)."""
    p = params(**o)
    rho = np.asarray(reduce(spectra.constant(p["rho"]), "reflectance"), np.float64)
    le = np.asarray(reduce(spectra.line(p["center"], p["width_nm"], p["L0"]), "emission"), np.float64)
    return np.broadcast_to(le / (1.0 - rho), (p["height"], p["width"], 3)).astype(np.float64)
