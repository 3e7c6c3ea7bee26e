"""A model's parameters: each declared once (`Spec`: default, valid range or choices, meaning) in the twin's
``PARAMS``, and read and range-checked from a scene Material (``material.params``) by `read`. Everything else that
names a model's parameters reads the declaration: the scene's check, the packed record, and the parameters of
the bsdf_furnace case (analytic_cases/bsdf_furnace.py).

Units. ``Spec.unit`` (reference_renderer.fields.UNITS) is the one statement of a parameter's unit: the scene's
value, the default and the range are in it. `read_all` converts to the dimension's SI unit (radians for an
angle), which the packed record, the kernel and the twin hold; an adapter asks the registry's
`Model.param_in` for the unit its renderer wants. Changing a declared unit is thus seen by every reader, and a
unit of the wrong dimension is refused where it is read."""

from __future__ import annotations

from dataclasses import dataclass

from reference_renderer import fields


@dataclass(frozen=True)
class Spec:
    """One parameter beyond albedo: its default, its valid range [lo, hi] (or ``choices``, a few reals), its
    meaning, ``kind`` int where only whole values mean something (a switch), and ``unit`` (a key of
    reference_renderer.fields.UNITS: "1" a ratio, "rad" or "deg" an angle) of the default, the range and a
    scene's value."""

    default: float
    lo: float
    hi: float
    doc: str
    choices: tuple | None = None
    kind: type = float
    unit: str = "1"

    def __post_init__(self):
        fields.si_unit(self.unit)   # an unknown unit is refused where it is declared


def read_all(material, path: str, params: dict[str, Spec]) -> list[float]:
    """Every parameter of ``params`` (a twin's PARAMS) read with `read` in its declared unit, in declaration
    order, and returned in its SI unit (what the record, the kernel and the twin hold)."""
    return [fields.convert(read(material, path, n, s.default, s.lo, s.hi, choices=s.choices), s.unit,
                           fields.si_unit(s.unit)) for n, s in params.items()]


def read(material, path: str, name: str, default: float, lo: float, hi: float, *, choices=None) -> float:
    """The parameter ``name`` (or its default), checked to be finite and in [lo, hi] (or one of ``choices``);
    an InputError names ``<path>.<name>`` and the valid range otherwise."""
    field = f"{path}.{name}"
    v = fields.number(material.params.get(name, default), field, fix=f"give a number in [{lo}, {hi}]")
    if choices is not None:
        return fields.choice(v, field, tuple(choices))
    return fields.within(v, field, lo, hi)
