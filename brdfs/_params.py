"""A model's parameters: each declared once (`Spec`: default, valid range or choices, meaning) in the twin's
``PARAMS``, and read and range-checked from a scene Material (``material.params``) by `read`. Everything else that
names a model's parameters reads the declaration: the scene's check, the packed record, and the parameters of
the bsdf_furnace case (analytic_cases/bsdf_furnace.py)."""

from __future__ import annotations

from dataclasses import dataclass

from reference_renderer import fields


@dataclass(frozen=True)
class Spec:
    """One parameter beyond albedo: its default, its valid range [lo, hi] (or ``choices``, a few reals), its
    meaning, and ``kind`` int where only whole values mean something (a switch)."""

    default: float
    lo: float
    hi: float
    doc: str
    choices: tuple | None = None
    kind: type = float


def read_all(material, path: str, params: dict[str, Spec]) -> list[float]:
    """Every parameter of ``params`` (a twin's PARAMS) read with `read`, in declaration order."""
    return [read(material, path, n, s.default, s.lo, s.hi, choices=s.choices) for n, s in params.items()]


def read(material, path: str, name: str, default: float, lo: float, hi: float, *, choices=None) -> float:
    """The parameter ``name`` (or its default), checked to be finite and in [lo, hi] (or one of ``choices``);
    an InputError names ``<path>.<name>`` and the valid range otherwise."""
    field = f"{path}.{name}"
    v = fields.number(material.params.get(name, default), field, fix=f"give a number in [{lo}, {hi}]")
    if choices is not None:
        return fields.choice(v, field, tuple(choices))
    return fields.within(v, field, lo, hi)
