"""Analytic cases: one module per case with PARAMETERS, scene(**p), expected(**p) and a derivation."""

from __future__ import annotations

from types import ModuleType

from . import interior_sphere

CASES: dict[str, ModuleType] = {interior_sphere.NAME: interior_sphere}


def get(name: str) -> ModuleType:
    return CASES[name]
