"""Command-line values shared by the subcommands: `--set NAME=VALUE` pairs and their values, and the settings of
a renderer spec (`cycles:pattern=blue_noise:light_tree=off`).

A `--set` value is read as JSON where it parses (numbers, booleans, lists, objects), else kept as text, so that
`--set rho=0.9`, `--set nee=false` and `--set bsdf=conductor` each mean what they say. A spec setting is read by
the parser its adapter's table gives for the key (`on_off`, `nonneg`, `unit_interval`, `count`, `choice`, …):
one reader for every adapter, so that the same mistake gets the same line whichever renderer it names."""

from __future__ import annotations

import json
from typing import Any, Callable

from reference_renderer.errors import InputError


def parse_value(text: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def parse_sets(items: list[str] | None) -> list[tuple[str, Any]]:
    """`--set` items → (name, value) pairs, in order; a missing '=' or an empty name is bad input."""
    out = []
    for it in items or []:
        if "=" not in it:
            raise InputError("--set", f"{it!r} has no '='", "write --set key=value")
        k, v = it.split("=", 1)
        if not k:
            raise InputError("--set", f"{it!r} has an empty key", "write --set key=value")
        out.append((k.strip(), parse_value(v)))
    return out


# -- the value parsers of a renderer spec's settings: text → value, ValueError("what to give") otherwise

def on_off(v: str) -> bool:
    if v in ("on", "true", "1", "yes"):
        return True
    if v in ("off", "false", "0", "no"):
        return False
    raise ValueError("on or off")


def _number(v: str, what: str) -> float:
    try:
        return float(v)
    except ValueError:
        raise ValueError(what) from None


def nonneg(v: str) -> float:
    x = _number(v, "a number >= 0")
    if not x >= 0:
        raise ValueError("a number >= 0")
    return x


def unit_interval(v: str) -> float:
    x = _number(v, "a number in [0, 1]")
    if not 0 <= x <= 1:
        raise ValueError("a number in [0, 1]")
    return x


def open_unit_interval(v: str) -> float:
    """A number in (0, 1]."""
    x = _number(v, "a number in (0, 1]")
    if not 0 < x <= 1:
        raise ValueError("a number in (0, 1]")
    return x


def count(minimum: int = 0) -> Callable[[str], int]:
    def f(v: str) -> int:
        try:
            x = int(v)
        except ValueError:
            raise ValueError(f"an integer >= {minimum}") from None
        if x < minimum:
            raise ValueError(f"an integer >= {minimum}")
        return x
    return f


def choice(table: dict | tuple, upper: bool = False) -> Callable[[str], str]:
    """One of the table's keys (its value is what the renderer is given); a tuple maps each name to itself.
    ``upper``: the text is read in upper case (LuxCore's names)."""
    table = table if isinstance(table, dict) else {x: x for x in table}

    def f(v: str) -> str:
        v = v.upper() if upper else v
        if v not in table:
            raise ValueError("one of " + ", ".join(table))
        return table[v]
    return f


def parse_spec_settings(arg: str | None, renderer: str, table: dict[str, Callable[[str], Any]]) -> dict:
    """`KEY=VALUE:KEY=VALUE` of a renderer spec → {key: parsed value}, each key read by ``table[key]``; an
    unknown key or a bad value is one InputError on --renderer naming the setting and what to give."""
    out = {}
    for part in [x for x in (arg or "").split(":") if x]:
        key, eq, text = part.partition("=")
        if not eq or key not in table:
            raise InputError("--renderer", f"unknown {renderer} setting {part!r}",
                             f"use {renderer.lower()}[:KEY=VALUE...] with KEY one of " + ", ".join(table))
        try:
            out[key] = table[key](text)
        except ValueError as exc:
            raise InputError("--renderer", f"{renderer} setting {key}={text!r} is not valid",
                             f"give {exc}" if str(exc) else "see docs/renderers.md") from None
    return out
