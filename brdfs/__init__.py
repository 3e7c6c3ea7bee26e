"""BSDF models: each is ``<name>.cl`` (the code the tracer runs) and ``<name>.py`` (its float64 numpy twin, which
declares the model: name, parameters, record packing, .cl deps and property plan; reference_renderer/bsdfs.py).

fredholm's own models are listed once, in brdfs/registry.py, which pyproject.toml names as the entry point of
the ``fredholm.bsdfs`` group; the tracer's registry loads them from there. See docs/adding-a-bsdf.md.
"""

from __future__ import annotations

from pathlib import Path

from reference_renderer import layout

HERE = Path(__file__).resolve().parent

# Reals in one material record: [type, albedo r, g, b, params...]; 60 parameter slots hold the compensated
# conductor's 48-value table (compensated_conductor.py).
MATERIAL_STRIDE = layout.MATERIAL_STRIDE   # re-exported; the record layout is reference_renderer/layout.py
PARAM_SLOTS = MATERIAL_STRIDE - 4
