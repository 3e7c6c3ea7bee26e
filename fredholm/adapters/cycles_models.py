r"""Cycles' own BSDF definitions (Blender 5.0), as float64 functions of what a furnace probe needs.

The Cycles adapter judges a Cycles material against Blender's definition of it, not against fredholm's model of
the same name where the two differ. `albedo(node, μ)` is the directional albedo a(μ) = ∫ f(ω_i, ω_o) cos θ_i dω_i
of one shader node of the job (cycles.py `material` writes them) at cos θ_o = μ, per RGB channel: in a furnace a
convex object's radiance towards the viewer is a(μ) L_env (analytic_cases/bsdf_furnace.py).

Diffuse BSDF, roughness 0: Lambert, f = colour/π (Blender manual, "Diffuse BSDF"; Cycles' bsdf_diffuse), so
a(μ) = colour at every μ: fredholm's Lambert, exactly.
"""

from __future__ import annotations

import numpy as np

from .base import NotTranslatable


def albedo(node: dict, mu: float) -> np.ndarray:
    """a(μ) per channel of one Cycles shader node of the job (NotTranslatable where Blender's definition is
    not pinned here)."""
    if not 0.0 < mu <= 1.0:
        raise NotTranslatable(f"a probe sees the back of a {node['node']} surface (cos θ_o = {mu:.3g})")
    kind = node["node"]
    if kind == "diffuse" and node["roughness"] == 0.0:
        return np.asarray(node["color"], np.float64)
    raise NotTranslatable(f"the albedo of Cycles' {kind} node is not derived")
