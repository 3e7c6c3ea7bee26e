"""Reading and range-checking a model's parameters from a scene Material (``material.params``)."""

from __future__ import annotations

import math

from reference_renderer.errors import InputError


def read(material, path: str, name: str, default: float, lo: float, hi: float, *, choices=None) -> float:
    """The parameter ``name`` (or its default), checked to be finite and in [lo, hi] (or one of ``choices``);
    an InputError names ``<path>.<name>`` and the valid range otherwise."""
    v = material.params.get(name, default)
    field = f"{path}.{name}"
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        raise InputError(field, f"{v!r} is not a finite number", f"give a number in [{lo}, {hi}]")
    v = float(v)
    if choices is not None:
        if v not in choices:
            raise InputError(field, f"{v:g} is not one of {', '.join(f'{c:g}' for c in choices)}",
                             "use " + " or ".join(f"{c:g}" for c in choices))
        return v
    if not (lo <= v <= hi):
        raise InputError(field, f"{v:g} is outside the valid range [{lo:g}, {hi:g}]",
                         f"give a value in [{lo:g}, {hi:g}]")
    return v
