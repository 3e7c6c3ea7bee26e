r"""What the working precision can represent: scenes whose numbers it cannot are refused at input.

The tracer squares its lengths. A sphere's intersection forms r² − |f − (f·d) d|² and |f|² − r² with f = o − c
(kernels/shape_sphere.cl), a disk its r², a rectangle and a triangle the cross products of their edges (an area,
the product of two lengths), NEE the squared distance to a light point and the pdf ratio d²/cos, the
orthographic camera its view width times pixel offsets. A length ℓ whose square underflows the smallest normal
number N_min of the precision (2^-126 in fp32, 2^-1022 in fp64) loses all its digits: a sphere of radius 1e-30
has r² = 0 in fp32 and every ray misses it (an image of 0 where L_e/(1 − ρ) is right). A square above the largest
number N_max (≈ 2^128, 2^1024) overflows to Inf. So every length the tracer squares must satisfy

    ℓ_min = 2^(e_min/2) = √N_min ≤ ℓ,   and   |x| ≤ ℓ_max = 2^(e_max/2 − 2)

for every coordinate x and length ℓ: a difference of two coordinates is at most 2ℓ_max per component and the
sum of three squared components at most 3(2ℓ_max)² = 3·2^(e_max − 2) < N_max. In fp32 that is
ℓ_min = 2^-63 ≈ 1.08e-19 and ℓ_max = 2^62 ≈ 4.6e18; in fp64 2^-511 ≈ 1.5e-154 and 2^510 ≈ 3.4e153.

Radiometric values (radiance, intensity) enter the per-sample moments squared (M2 about the shift) and meet
the same pdf ratios; a nonzero one must lie in [ℓ_min, ℓ_max] too (zero is exact and allowed).

The lengths checked: sphere and disk radii, rectangle edges, the edges of every triangle (after the mesh's
scale), the orthographic view width; the coordinates: shape centres and corners, mesh vertices (after scale and
translation), light positions, camera positions and targets, probe origins and points, motion translations.
"""

from __future__ import annotations

import numpy as np

from .errors import InputError
from .spectra import Spectrum

# (smallest length, largest coordinate) per precision: √N_min and 2^(e_max/2 − 2)
LIMITS = {"f32": (2.0 ** -63, 2.0 ** 62), "f64": (2.0 ** -511, 2.0 ** 510)}


def _fix(precision: str) -> str:
    return "render with --precision f64" if precision == "f32" else "rescale the scene"


def _length(v: float, field: str, precision: str) -> None:
    lo, hi = LIMITS[precision]
    if not lo <= abs(v) <= hi:
        raise InputError(field, f"length {v:g} is outside [{lo:.3g}, {hi:.3g}], what {precision} can square",
                         _fix(precision))


def _coords(x, field: str, precision: str) -> None:
    hi = LIMITS[precision][1]
    a = np.abs(np.asarray(x, np.float64))
    if a.size and a.max() > hi:
        raise InputError(field, f"coordinate {a.max():g} is above {hi:.3g}, what {precision} can square",
                         _fix(precision))


def _radiometric(v, field: str, precision: str) -> None:
    vals = np.asarray(v.values if isinstance(v, Spectrum) else v, np.float64).ravel()
    vals = np.abs(vals[vals != 0])
    lo, hi = LIMITS[precision]
    if vals.size and not (vals.min() >= lo and vals.max() <= hi):
        bad = vals.min() if vals.min() < lo else vals.max()
        raise InputError(field, f"value {bad:g} is outside [{lo:.3g}, {hi:.3g}], what {precision} can square",
                         _fix(precision))


def check(scene, precision: str) -> None:
    """Raise InputError naming the first field of a validated ``scene`` that ``precision`` cannot represent."""
    checks = {"coords": _coords, "length": _length, "radiometric": _radiometric}
    for i, sh in enumerate(scene.shapes):
        p = f"shapes[{i}]"
        for kind, value, field in sh.limit_checks(p):   # each shape kind's own lengths and coordinates (shapes/)
            checks[kind](value, field, precision)
        if sh.motion is not None:
            for j, key in enumerate(sh.motion.keys):
                _coords(key.translate, f"{p}.motion.keys[{j}].translate", precision)
        if sh.emission is not None:
            _radiometric(sh.emission.radiance, f"{p}.emission.radiance", precision)
    for i, pl in enumerate(scene.point_lights):
        for kind, value, field in pl.limit_checks(f"lights[{i}]"):
            checks[kind](value, field, precision)
    if scene.environment is not None:
        _radiometric(scene.environment.radiance, "environment.radiance", precision)
    for kind, value, field in scene.sensor.limit_checks():
        checks[kind](value, field, precision)
