"""Case parameters: defaults, types and valid ranges, checked with errors that name the parameter."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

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
            if not isinstance(v, bool):
                raise InputError(name, f"expected true or false, got {v!r}", f"write {name}=true or {name}=false")
            return v
        if self.kind is tuple:   # positive numbers, each in [lo, hi] (or the open ends) where those are given
            if not isinstance(v, (list, tuple)) or len(v) != len(self.default) or not all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and x > 0
                    for x in v):
                raise InputError(name, f"expected {len(self.default)} positive numbers, got {v!r}",
                                 f"write {name}=[{', '.join(str(x) for x in self.default)}]")
            for i, x in enumerate(v):
                if not self._in_range(float(x)):
                    raise InputError(f"{name}[{i}]", f"{x} is outside {self._range()}",
                                     f"give each of {name} in {self._range()}")
            return tuple(float(x) for x in v)
        if self.kind is str:
            if self.choices and v not in self.choices:
                raise InputError(name, f"unknown value {v!r}", "use one of " + ", ".join(self.choices))
            return v
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise InputError(name, f"expected a number, got {v!r}", f"write {name}=<number>")
        if self.kind is int:
            if isinstance(v, float) and not v.is_integer():
                raise InputError(name, f"expected an integer, got {v}", "give a whole number")
            v = int(v)
        else:
            v = float(v)
            if not math.isfinite(v):
                raise InputError(name, f"{v} is not finite", "give a finite number")
        if not self._in_range(v):
            raise InputError(name, f"{v} is outside {self._range()}", f"give a value in {self._range()}")
        return v

    def _in_range(self, v: float) -> bool:
        if self.lo is not None and (v < self.lo or (self.open_lo and v <= self.lo)):
            return False
        return self.hi is None or (v < self.hi if self.open_hi else v <= self.hi)

    def _range(self) -> str:
        lo = "(" if self.open_lo or self.lo is None else "["
        hi = ")" if self.open_hi or self.hi is None else "]"
        return f"{lo}{self.lo if self.lo is not None else '−∞'}, {self.hi if self.hi is not None else '∞'}{hi}"


def resolve(case: str, spec: dict[str, Param], overrides: dict) -> dict:
    out = {k: p.default for k, p in spec.items()}
    for k, v in overrides.items():
        if k not in spec:
            raise InputError(k, f"unknown parameter of {case}", "use one of " + ", ".join(spec))
        out[k] = spec[k].check(k, v)
    return out
