r"""Cycles' own BSDF definitions (Blender 5.0), as float64 functions of what a furnace probe needs.

The Cycles adapter judges a Cycles material against Blender's definition of it, not against fredholm's model of
the same name where the two differ. `albedo(node, μ)` is the directional albedo a(μ) = ∫ f(ω_i, ω_o) cos θ_i dω_i
of one shader node of the job (cycles.py `material` writes them) at cos θ_o = μ, per RGB channel: in a furnace a
convex object's radiance towards the viewer is a(μ) L_env (analytic_cases/bsdf_furnace.py).

Diffuse BSDF, roughness 0: Lambert, f = colour/π (Blender manual, "Diffuse BSDF"; Cycles' bsdf_diffuse), so
a(μ) = colour at every μ: fredholm's Lambert, exactly.

Metallic BSDF, distribution GGX, Fresnel type Physical Conductor (Cycles' intern/cycles/kernel: svm/closure.h
for the node, closure/bsdf_microfacet.h for the closure, closure/bsdf_util.h for the Fresnel), as read from
Blender's source:
  * α = Roughness² (the node squares its clamped Roughness input into alpha_x = alpha_y; anisotropy 0);
  * D: GGX, α²/(π (1 − cos²θ_h + α² cos²θ_h)²) (bsdf_D);
  * masking-shadowing: the height-correlated Smith form G₂ = 1/(1 + Λ(ω_i) + Λ(ω_o)) with the exact GGX
    Λ = (√(1 + α² tan²θ) − 1)/2 (bsdf_G, bsdf_lambda: Heitz 2014 eq. 72), not the separable G₁G₁;
  * eval f cos θ = F(ω·h) D G₂/(4 cos θ_view), i.e. f = F D G₂/(4 cos θ_i cos θ_o), zero for pairs on opposite
    sides (a reflection below the horizon is lost: single scattering);
  * F: the exact unpolarized Fresnel reflectance of the complex index n + ik from vacuum (fresnel_conductor →
    fresnel_conductor_polarized, Born & Wolf §14.4.1), not the F82 tint fit and not the older approximate
    conductor formula ((n² + k²)cos² − 2n cos + 1)/(…) of Cycles before 4.2 (which at n = 1.5, k = 0 is 30–40 %
    off the exact one in a(μ); the render decides between them: see tests/test_cycles.py);
  * no energy compensation: distribution GGX leaves energy_scale = 1 (only MULTI_GGX, the node's default,
    applies Kulla–Conty tables, which are not derived here: refused in cycles.py);
  * thin film thickness 0 (below THINFILM_THICKNESS_CUTOFF: no iridescence); Base Color and Edge Tint are
    F82's inputs and unused by the physical conductor; a grey tint is the closure weight (a Mix Shader with a
    black emission, cycles_job.py).
That is fredholm's GGX conductor (brdfs/conductor.py: the same D, Λ, G₂ and Fresnel) at α = Roughness², so
a(μ) = tint · E(μ) with E the single-scattering albedo of brdfs/conductor.py — the case's own quadrature
(microfacet.single_scatter_albedo, error ≤ microfacet.ERROR_BOUND = 1e-6), evaluated at each facet's μ.
"""

from __future__ import annotations

import functools

import numpy as np

from brdfs import conductor, microfacet

from .base import NotTranslatable

# the quadrature's error bound on a(μ) (brdfs/microfacet.py; asserted at the hardest μ in tests/test_cycles.py)
ERROR_BOUND = microfacet.ERROR_BOUND


def metallic_alpha(roughness: float) -> float:
    """Blender's microfacet α of the Metallic (and Glossy) BSDF's Roughness input: α = Roughness²."""
    r = min(max(float(roughness), 0.0), 1.0)
    return r * r


def roughness_of_alpha(alpha: float) -> float:
    """The Roughness input that gives α (the float32 Blender stores, so that the expected value uses exactly
    the α Blender renders)."""
    return float(np.float32(np.sqrt(alpha)))


@functools.lru_cache(maxsize=4096)
def _conductor_albedo(alpha: float, n: float, k: float, mu: float) -> float:
    return float(np.asarray(conductor.albedo(1.0, (alpha, 0.0, n, k), mu)).ravel()[0])


def albedo(node: dict, mu: float, alpha_of=metallic_alpha) -> np.ndarray:
    """a(μ) per channel of one Cycles shader node of the job (NotTranslatable where Blender's definition is
    not pinned here). ``alpha_of`` maps the node's Roughness to α (Blender's: metallic_alpha; a test plants a
    wrong one)."""
    if not 0.0 < mu <= 1.0:
        raise NotTranslatable(f"a probe sees the back of a {node['node']} surface (cos θ_o = {mu:.3g})")
    kind = node["node"]
    if kind == "diffuse" and node["roughness"] == 0.0:
        return np.asarray(node["color"], np.float64)
    if kind == "metallic" and node["distribution"] == "GGX" and node["fresnel"] == "PHYSICAL_CONDUCTOR" \
            and node.get("thin_film", 0.0) == 0.0:
        a = alpha_of(node["roughness"])
        return node["weight"] * np.array([_conductor_albedo(a, float(n), float(k), float(mu))
                                          for n, k in zip(node["ior"], node["extinction"])])
    raise NotTranslatable(f"the albedo of Cycles' {kind} node is not derived")
