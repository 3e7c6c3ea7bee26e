"""Case parameters: defaults, types and valid ranges, checked with errors that name the parameter."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from reference_renderer import fields
from reference_renderer.errors import InputError


@dataclass(frozen=True)
class Param:
    default: Any
    kind: type
    doc: str
    lo: float | None = None
    hi: float | None = None
    choices: tuple | None = None
    open_lo: bool = False
    open_hi: bool = False
    rgb: bool = False   # a colour: one number (grey) or three, one per RGB channel, each in the range

    def check(self, name: str, v: Any) -> Any:
        if self.rgb and isinstance(v, (list, tuple)):
            if len(v) != 3:
                raise InputError(name, f"expected one number or 3 (R, G, B), got {len(v)}",
                                 f"write {name}=<number> or {name}=[r, g, b]")
            return tuple(self._number(f"{name}[{i}]", x) for i, x in enumerate(v))
        return self._number(name, v)

    def _number(self, name: str, v: Any) -> Any:
        if self.kind is bool:
            return fields.boolean(v, name, fix=f"write {name}=true or {name}=false")
        if self.kind is tuple:   # positive numbers, each in [lo, hi] (or the open ends) where those are given
            if not isinstance(v, (list, tuple)) or len(v) != len(self.default) or not all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and x > 0
                    for x in v):
                raise InputError(name, f"expected {len(self.default)} positive numbers, got {v!r}",
                                 f"write {name}=[{', '.join(str(x) for x in self.default)}]")
            rng = fields.interval(self.lo, self.hi, self.open_lo, self.open_hi)
            return tuple(self._range(f"{name}[{i}]", float(x), f"give each of {name} in {rng}")
                         for i, x in enumerate(v))
        if self.kind is str:
            return fields.choice(v, name, self.choices) if self.choices else v
        if self.kind is int:
            return self._range(name, fields.integer(v, name))
        return self._range(name, fields.number(v, name))

    def _range(self, name: str, v, fix: str | None = None):
        return fields.within(v, name, self.lo, self.hi, open_lo=self.open_lo, open_hi=self.open_hi, fix=fix)


def resolve(case: str, spec: dict[str, Param], overrides: dict) -> dict:
    out = {k: p.default for k, p in spec.items()}
    for k, v in overrides.items():
        if k not in spec:
            raise InputError(k, f"unknown parameter of {case}", "use one of " + ", ".join(spec))
        out[k] = spec[k].check(k, v)
    return out
