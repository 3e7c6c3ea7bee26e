r"""How the case's spectra reach an RGB renderer, and how its image is carried back to the case's XYZ channels.

`to_rgb` is the tracer's own RGB-mode reduction (reference_renderer.spectra: a reflectance ρ(λ) as
M·XYZ(ρ·D65)/Y(D65), an emission L(λ) as M·XYZ(L), M = XYZ → linear sRGB); `reduce_rgb` is what Cycles and LuxCore
are sent, the same with negative channels set to 0; `srgb_to_xyz` is M⁻¹, through which an RGB renderer's image
and its reduced closed form (the case's ``expected_reduced(reduce, **p)``) are judged in XYZ, the spectral
cases' channels. `Reduction` pairs a renderer's reduction rule with its matrix (Mitsuba has its own of both).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np


def to_rgb(value, role: str = "reflectance") -> tuple[float, float, float]:
    """A grey, RGB or spectral value as linear sRGB: a spectrum by the tracer's own RGB-mode reduction
    (spectra.reflectance_to_rgb: M·XYZ(ρ·D65)/Y(D65); radiance_to_rgb: M·XYZ(L)), role "reflectance" or
    "emission"."""
    from reference_renderer import spectra

    if isinstance(value, spectra.Spectrum):
        f = spectra.reflectance_to_rgb if role == "reflectance" else spectra.radiance_to_rgb
        return tuple(float(x) for x in f(value))
    if isinstance(value, (int, float)):
        return (float(value),) * 3
    return tuple(float(x) for x in value)


def srgb_to_xyz() -> np.ndarray:
    """The inverse of the tracer's XYZ → linear sRGB matrix (spectra.xyz_to_srgb_matrix, colour-science's): an RGB
    renderer's image and its reduced closed form are judged in XYZ, the spectral cases' channels."""
    from reference_renderer import spectra

    return np.linalg.inv(spectra.xyz_to_srgb_matrix())


def reduce_rgb(value, role: str) -> np.ndarray:
    """The linear sRGB (Rec.709) that a spectrum, grey or RGB value is sent to an RGB renderer as (Cycles,
    LuxCore): the tracer's own RGB-mode reduction (to_rgb) with negative channels set to 0, the `reduce` of the
    cases' expected_reduced. A spectrum outside the sRGB gamut reduces to a negative channel (spectral_sphere's albedo:
    R = -0.228), which no RGB renderer's reflectance can be; Cycles itself treats a negative colour as 0
    (measured: the interior sphere with that albedo sent as is rendered L_e,R, the ρ_R = 0 answer)."""
    return np.maximum(np.asarray(to_rgb(value, role), np.float64), 0.0)


REDUCED = ("the spectra sent as linear Rec.709 by the tracer's RGB-mode reduction (spectra.reflectance_to_rgb: "
           "M XYZ(rho D65)/Y(D65); radiance_to_rgb: M XYZ(L)), negative channels set to 0, then the case's closed "
           "form per channel (expected_reduced)")


@dataclass(frozen=True)
class Reduction:
    """An RGB renderer's reduction of the case's spectra: `reduce(value, role)` → its 3 channels (role
    "reflectance" or "emission"), `to_xyz` its RGB → XYZ matrix, `text` the rule in words (the model definition)."""

    reduce: Callable
    to_xyz: Callable[[], np.ndarray]
    text: str


# the reduction Cycles and LuxCore are sent (to_rgb with negatives at 0), judged through the tracer's matrix
TRACER = Reduction(reduce_rgb, srgb_to_xyz, REDUCED)
