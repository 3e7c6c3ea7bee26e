"""Analytic cases: one module per case with NAME, PARAMETERS (defaults, types, ranges), scene(**p),
expected(**p) (float64, the shape of the image) and a docstring that derives the closed form and cites it.
A case whose closed form holds only for the mean over pixels sets PER_PIXEL = False."""

from __future__ import annotations

from types import ModuleType

from . import (bsdf_furnace, closed_box, colorchecker_furnace, convex_furnace, form_factors, generalized_furnace,
               integrating_sphere, interior_cap, interior_point, interior_sphere, mesh_furnace, mirror_sphere,
               moving_box, narrowband_sphere, spectral_sphere, time_emission)

CASES: dict[str, ModuleType] = {m.NAME: m for m in (interior_sphere, interior_cap, interior_point,
                                                     integrating_sphere, closed_box, convex_furnace, bsdf_furnace,
                                                     generalized_furnace, form_factors, mirror_sphere,
                                                     spectral_sphere, narrowband_sphere, colorchecker_furnace,
                                                     moving_box, time_emission, mesh_furnace)}


def get(name: str) -> ModuleType:
    return CASES[name]
