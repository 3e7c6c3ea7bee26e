"""Analytic cases: one module per case, each satisfying the protocol of analytic_cases/case.py (NAME, PARAMETERS,
params, scene, expected, and a docstring that derives the closed form and cites it).

The cases are discovered: every public module of this directory that declares a NAME is a case, so adding a case
is adding its module (docs/adding-a-case.md). `CASES` maps each name to its `Case` (the typed view with the
optional hooks' defaults); `get(name)` returns one; `register(module)` adds a case from elsewhere (tests)."""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path
from types import ModuleType

from .case import AnalyticCase, Case

__all__ = ["AnalyticCase", "CASES", "Case", "discover", "get", "register"]

CASES: dict[str, Case] = {}


def register(module: ModuleType) -> Case:
    """Add a case module (checked against the protocol); a second module of the same NAME is an error."""
    case = Case(module)
    if case.NAME in CASES and CASES[case.NAME].module is not module:
        raise ValueError(f"two cases are named {case.NAME!r}: {CASES[case.NAME].module.__name__}, {module.__name__}")
    CASES[case.NAME] = case
    return case


def discover(directory: Path, package: str) -> list[Case]:
    """Import every public module of `directory` (the package `package`) that declares NAME, in name order."""
    found = []
    for info in sorted(pkgutil.iter_modules([str(directory)]), key=lambda i: i.name):
        if info.name.startswith("_") or info.name == "case" or info.ispkg:
            continue
        mod = importlib.import_module(f"{package}.{info.name}")
        if hasattr(mod, "NAME"):
            found.append(register(mod))
    return found


def get(name: str) -> Case:
    return CASES[name]


discover(Path(__file__).resolve().parent, __name__)
