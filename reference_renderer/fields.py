"""Reading and checking JSON fields: one reader per kind of value, for the scene, motion, spectra, BSDF and case
parameters.

Every reader takes the value and its JSON path (``shapes[0].emission.radiance``, ``materials.m.alpha``) and
returns the value in its checked form, or raises `InputError` naming the path, the problem and the fix, the one
line the CLI prints (exit 2). A reader never repairs a value: a NaN, an infinity, a string where a number belongs
or an unknown key is refused, never replaced.

Colour values (a grey number, an RGB triple or a spectrum) are read by `spectra.colour`, which builds on these.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from .errors import InputError

Vec3 = tuple[float, float, float]


def shown(x: Any) -> str:
    """A value as the user wrote it: its JSON text where it has one, else its Python repr."""
    try:
        return json.dumps(x)
    except (TypeError, ValueError):
        return repr(x)


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def number(x: Any, path: str, *, fix: str = "give a finite number") -> float:
    """A finite number (an int or a float; true and false are not numbers)."""
    if not _is_number(x):
        try:
            text = json.dumps(x)
        except (TypeError, ValueError):
            text = type(x).__name__
        raise InputError(path, f"expected a number, got {text}", fix)
    v = float(x)
    if not math.isfinite(v):
        raise InputError(path, f"{v} is not finite", fix)
    return v


def interval(lo: float | None, hi: float | None, open_lo: bool = False, open_hi: bool = False) -> str:
    """The interval [lo, hi] as text, ( or ) at an open or missing end, −∞ and ∞ for a missing one."""
    a = "(" if open_lo or lo is None else "["
    b = ")" if open_hi or hi is None else "]"
    return f"{a}{lo if lo is not None else '−∞'}, {hi if hi is not None else '∞'}{b}"


def within(v: float, path: str, lo: float | None = None, hi: float | None = None, *, open_lo: bool = False,
           open_hi: bool = False, fix: str | None = None) -> float:
    """``v`` (already a number) inside [lo, hi], either end open or absent."""
    ok = lo is None or (v > lo if open_lo else v >= lo)
    ok = ok and (hi is None or (v < hi if open_hi else v <= hi))
    if not ok:
        rng = interval(lo, hi, open_lo, open_hi)
        raise InputError(path, f"{v} is outside {rng}", fix or f"give a value in {rng}")
    return v


def positive(x: Any, path: str) -> float:
    v = number(x, path)
    if v <= 0:
        raise InputError(path, f"{v} is not positive", "give a value > 0")
    return v


def integer(x: Any, path: str, lo: int | None = None, hi: int | None = None) -> int:
    """A whole number (an int, or a float with no fractional part), in [lo, hi] where given."""
    if isinstance(x, bool) or not (isinstance(x, int) or (isinstance(x, float) and x.is_integer())):
        raise InputError(path, f"expected an integer, got {shown(x)}", "give a whole number")
    v = int(x)
    if lo is not None and v < lo:
        raise InputError(path, f"{v} is below {lo}", f"give an integer >= {lo}")
    if hi is not None and v > hi:
        raise InputError(path, f"{v} is above {hi}", f"give an integer <= {hi}")
    return v


def boolean(x: Any, path: str, *, fix: str = "write true or false") -> bool:
    if not isinstance(x, bool):
        raise InputError(path, f"expected true or false, got {shown(x)}", fix)
    return x


def choice(x: Any, path: str, options: tuple) -> Any:
    """One of ``options`` (compared by value, so 1 and 1.0 are one choice)."""
    if x not in options:
        raise InputError(path, f"unknown value {shown(x)}", "use one of " + ", ".join(str(o) for o in options))
    return x


def obj(x: Any, path: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()) -> dict:
    """A JSON object whose keys are all in ``allowed`` and include ``required``. The top level has path ""."""
    if not isinstance(x, dict):
        raise InputError(path or "scene", "expected a JSON object", "write it as {\"key\": value, ...}")
    for k in x:
        if k not in allowed:
            raise InputError(f"{path}.{k}" if path else k, "unknown key",
                             "remove it; allowed keys are " + ", ".join(allowed))
    for k in required:
        if k not in x:
            raise InputError(f"{path}.{k}" if path else k, "missing", "add it")
    return x


def vec3(x: Any, path: str) -> Vec3:
    """Three finite numbers, from a list, a tuple or a numpy array."""
    if isinstance(x, np.ndarray):
        x = x.tolist()
    if not isinstance(x, (list, tuple)) or len(x) != 3:
        raise InputError(path, "expected a list of 3 numbers", "write it as [x, y, z]")
    return tuple(number(v, f"{path}[{i}]") for i, v in enumerate(x))  # type: ignore[return-value]


def numbers(x: Any, path: str, n_min: int = 1) -> list[float]:
    """A list of at least ``n_min`` finite numbers."""
    if not isinstance(x, (list, tuple)) or len(x) < n_min:
        raise InputError(path, f"expected a list of at least {n_min} numbers", "write it as [a, b, ...]")
    return [number(v, f"{path}[{i}]") for i, v in enumerate(x)]


def unit(v: Vec3, path: str) -> Vec3:
    """``v`` (already a vec3) divided by its length; a zero vector has no direction."""
    n = math.sqrt(sum(c * c for c in v))
    if n == 0.0:
        raise InputError(path, "zero-length vector", "give a non-zero direction")
    return (v[0] / n, v[1] / n, v[2] / n)


def direction(x: Any, path: str) -> Vec3:
    """A unit vector from any non-zero vec3."""
    return unit(vec3(x, path), path)


def typed_items(x: Any, path: str, kinds: tuple[str, ...]):
    """The entries of a JSON list of objects, each with a ``type`` among ``kinds``: (entry path, entry, type)."""
    if not isinstance(x, list):
        raise InputError(path, "expected a list", f"write [{{\"type\": \"{kinds[0]}\", ...}}]")
    for i, item in enumerate(x):
        p = f"{path}[{i}]"
        if not isinstance(item, dict) or "type" not in item:
            raise InputError(f"{p}.type", "missing", "give " + ", ".join(kinds[:-1]) + " or " + kinds[-1])
        yield p, item, choice(item["type"], f"{p}.type", kinds)


# Units of a model's parameters (brdfs/_params.Spec.unit): name -> (dimension, the value of one unit in the
# dimension's SI unit). A material record, the kernels and the twins hold every parameter in its SI unit (an
# angle in radians, a ratio as it is); a scene, a case and an adapter read the declared unit and convert here.
UNITS = {"1": ("ratio", 1.0), "rad": ("angle", 1.0), "deg": ("angle", math.pi / 180)}
SI = {"ratio": "1", "angle": "rad"}


def si_unit(unit: str) -> str:
    """The SI unit of ``unit``'s dimension ("rad" for "deg"); a ValueError for a unit not in UNITS."""
    if unit not in UNITS:
        raise ValueError(f"unknown unit {unit!r}: use one of {', '.join(UNITS)}")
    return SI[UNITS[unit][0]]


def convert(v: float, unit: str, to: str) -> float:
    """``v`` in ``unit`` expressed in ``to``; a ValueError for an unknown unit or one of another dimension (an
    adapter that needs an angle refuses a ratio, never reads it as one)."""
    si_unit(unit), si_unit(to)
    if UNITS[unit][0] != UNITS[to][0]:
        raise ValueError(f"cannot convert {unit!r} ({UNITS[unit][0]}) to {to!r} ({UNITS[to][0]})")
    return v if unit == to else float(v) * UNITS[unit][1] / UNITS[to][1]
