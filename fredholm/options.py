"""Command-line values shared by the subcommands: `--set NAME=VALUE` pairs and their values.

A value is read as JSON where it parses (numbers, booleans, lists, objects), else kept as text, so that
`--set rho=0.9`, `--set nee=false` and `--set bsdf=conductor` each mean what they say."""

from __future__ import annotations

import json
from typing import Any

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
