"""Reading and range-checking a model's parameters from a scene Material (``material.params``)."""

from __future__ import annotations

from reference_renderer import fields


def read(material, path: str, name: str, default: float, lo: float, hi: float, *, choices=None) -> float:
    """The parameter ``name`` (or its default), checked to be finite and in [lo, hi] (or one of ``choices``);
    an InputError names ``<path>.<name>`` and the valid range otherwise."""
    field = f"{path}.{name}"
    v = fields.number(material.params.get(name, default), field, fix=f"give a number in [{lo}, {hi}]")
    if choices is not None:
        return fields.choice(v, field, tuple(choices))
    return fields.within(v, field, lo, hi)
