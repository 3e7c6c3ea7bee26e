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
    off the exact one in a(μ); the render decides between them: see tests/test_cycles_render.py);
  * no energy compensation: distribution GGX leaves energy_scale = 1 (only MULTI_GGX, the node's default,
    applies the albedo tables: below, for the Glossy BSDF; the Metallic BSDF's MULTI_GGX is refused);
  * thin film thickness 0 (below THINFILM_THICKNESS_CUTOFF: no iridescence); Base Color and Edge Tint are
    F82's inputs and unused by the physical conductor; a grey tint is the closure weight (a Mix Shader with a
    black emission, cycles_job.py).
That is fredholm's GGX conductor (brdfs/conductor.py: the same D, Λ, G₂ and Fresnel) at α = Roughness², so
a(μ) = tint · E(μ) with E the single-scattering albedo of brdfs/conductor.py — the case's own quadrature
(microfacet.single_scatter_albedo, error ≤ microfacet.ERROR_BOUND = 1e-6), evaluated at each facet's μ.

Metallic BSDF, distribution Beckmann, physical conductor: the same node, closure and Fresnel (α = Roughness²,
no energy compensation), with the Beckmann D (bsdf_D: exp(−tan²θ_h/α²)/(π α² cos⁴θ_h), exact) and Blender's
Beckmann Λ, which is not Smith's exact (e^(−a²)/(a√π) − erfc a)/2 but Walter et al. 2007's rational fit (their
eq. 27 for G₁ = 1/(1 + Λ), written as Λ): with a = 1/(α tan θ),
    Λ(a) = (1 − 1.259a + 0.396a²)/(3.535a + 2.181a²)   where α² tan²θ ≥ 0.39 (a ≤ 1.601), and 0 elsewhere
(bsdf_lambda_from_sqr_alpha_tan_n). The cut is nearly continuous (the fit is −5.6e−5 just inside it) but a kink
at cos θ = α/√(α² + 0.39); G₂ = 1/(1 + Λ(ω_i) + Λ(ω_o)) of that Λ. a(μ) = tint · the single-scattering quadrature
of brdfs/microfacet.py over normals with this Λ substituted and the cut's cosine on the light side a breakpoint
(microfacet.single_scatter_albedo's lam and light_kink; error ≤ ERROR_BOUND, checked at the grazing facet by an
independent rule over light directions split at the cut: tests/test_cycles_models.py). It differs from fredholm's
Beckmann conductor (exact Λ) by 0.2 % at μ = 0.02 (α = 0.3, n = 1.5), less elsewhere: far below a furnace row's
resolution, so the render cannot tell the two Λ apart; it can tell Beckmann from GGX and α = Roughness² from
α = Roughness. Sampling: with a constant world Cycles disables the background light (LightManager: no spatially
varying background, no portal), so the furnace is pure BSDF sampling, and Blender's Beckmann sampler draws the
visible normals of the exact Λ (Heitz & d'Eon 2014, Jakob's routine) while the weight eval/pdf uses the fitted
one: the render's expectation is a(μ) (1 + Λ_fit(μ))/(1 + Λ_exact(μ)), 0.2 % below a(μ) at μ = 0.02 and equal
to it where the view lies inside the cut; that too is below the row's resolution (`beckmann_sampled_albedo`
gives it; a row of 16 × 32 spp does not tell it from a(μ): reports/renderers/evidence.md §2.2).

Metallic BSDF, Roughness 0, physical conductor (fredholm's mirror): α = 0 makes the closure singular
(bsdf_microfacet_eval_flag below BSDF_ROUGHNESS_SQ_THRESH: no eval, only the sample H = N), whose weight is the
Fresnel reflectance at the view's cosine, fresnel_conductor(μ, n + ik), times the tint: a(μ) = tint · F(μ), our
mirror exactly.

Glossy BSDF, distribution GGX or Beckmann (svm/closure.h, the CLOSURE_BSDF_MICROFACET_GGX_ID/BECKMANN_ID case;
closure/bsdf_microfacet.h): α = saturate(Roughness)², the closure's weight the Color input, and the setup
(bsdf_microfacet_ggx_setup, …_beckmann_setup) leaves MicrofacetFresnel::NONE, whose microfacet_fresnel returns
reflectance 1: the same D, Λ (the exact GGX one; for Beckmann the fitted, cut Λ above) and G₂ as the Metallic
BSDF with F ≡ 1, energy_scale 1 (only MULTI_GGX compensates). No fredholm model has F ≡ 1 (its conductor and
mirror take n ≥ 0.01), so the Glossy BSDF is a settings variant of the conductor and mirror rows
(cycles.py, conductor_node=glossy) judged against this definition: a(μ) = colour · E₁(μ), E₁ the
single-scattering quadrature of brdfs/microfacet.py with F = 1 (error ≤ ERROR_BOUND; Beckmann with Blender's Λ
and its cut a light-side breakpoint), and a(μ) = colour at Roughness 0 (singular: the sample H = N of weight 1).
The row's n and k play no part.

Refraction BSDF, GGX (the CLOSURE_BSDF_MICROFACET_GGX_REFRACTION_ID case; bsdf_microfacet_ggx_refraction_setup):
α = Roughness², IOR η from outside and 1/η on a back face, the weight the Color input, MicrofacetFresnel::NONE:
transmittance 1 except where the microfacet reflects totally (fresnel_dielectric = 1: transmittance 0), and no
reflection lobe (eval and sample refuse pairs on the view's side). The eval is the Glass BSDF's refraction term
above with (1 − F) replaced by that 0/1 factor: Walter's transmission lobe without its Fresnel and without the
1/e² radiance scaling, so a(±μ) = colour · rough_dielectric.transmission_albedo(fresnel=False), the refracted
part of power_albedo's quadrature with F ≡ 1 over the normals that refract (error ≤ 1e-6: the same rule and
breakpoints, the TIR kink among them). Judged on the disk (cycles.py, glass_node=refraction). Roughness 0 is
the singular refraction H = N of weight 1 (0 at total internal reflection).

Fresnel node (svm/fresnel.h, svm_node_fresnel): Fac = fresnel_dielectric_cos(ω_i·N, η) with η = max(IOR, 1e-5),
1/η on a back face (SD_BACKFACING), N the shading normal, which Cycles turns towards the viewer on a back face
(flat shading: the facet's normal): the exact unpolarized dielectric Fresnel of the interface seen from the
viewer's side, from outside and from inside alike, and 1 at total internal reflection. The glass many users
build, Mix Shader(Fac = Fresnel(η); Refraction BSDF(η), Glossy BSDF), both Roughness 0 and white
(glass_node=mix), is then F δ_reflect + (1 − F) δ_refract at every event (the Mix Shader scales the closures'
weights by 1 − Fac and Fac): R + T = 1, the lossless glass, and `albedo` returns 1 (the closed icosphere is
invisible) as for the Glass BSDF. (A furnace reads R + T only: any factor in [0, 1] mixes to 1 wherever the
light refracts, and on a sphere the internal angle never reaches total internal reflection, so the row tests
that the two closures add to a lossless interface, e.g. that the Refraction BSDF carries no 1 − F of its own,
not the Fresnel node's value itself.)

Glossy BSDF, distribution Multiscatter GGX, Color c, Roughness r (svm/closure.h: the GGX closure of weight c,
no Fresnel, then bsdf_microfacet_setup_fresnel_constant with F_ss = c; closure/bsdf_microfacet.h:
microfacet_ggx_preserve_energy, bsdf_microfacet_ggx_eval/_sample):
  * α = r² (saturated), the single-scattering GGX lobe above with F ≡ 1;
  * E_t = lookup_table_read_2D(√√(α_x α_y) = r, μ_view, ggx_E, 32, 32), Ē_t = lookup_table_read(r, ggx_Eavg, 32);
    energy_scale = 1/E_t multiplies eval and the sample's eval; where c ≠ 1 the weight is also multiplied by
    (1 + F_ms (1 − E_t)/E_t)/energy_scale with F_ms = c Ē_t/(1 − c(1 − Ē_t)) (Kulla & Conty's appendix with one
    F_ss cancelled). So a(μ) = c E(μ) (1 + F_ms (1 − E_t(μ))/E_t(μ)), E/E_t at c = 1 (F_ms(1) = 1: the two
    branches agree), E our single-scattering quadrature at α;
  * the tables (app/cycles_precompute.cpp, generated once into scene/shader.tables): ggx_E[y·32 + x] is the mean
    of eval/pdf of bsdf_microfacet_ggx_sample (no Fresnel, energy_scale 1, a reflection below the horizon 0),
    i.e. the F = 1 single-scattering albedo, at Roughness clamp(x/31, 1e−4, 1) (α its square) and μ =
    clamp(y/31, 1e−4, 1), saturated to [0, 1]; ggx_Eavg[x] the mean of 2μE(μ) over μ uniform: 2∫₀¹ E μ dμ.
    Node 0 of Roughness is α = 1e−8, α² below BSDF_ROUGHNESS_SQ_THRESH = 2e−10 (svm/types.h): the closure is
    singular there (sample H = N, eval/pdf = F = 1), so that column is 1 (and Ē = 1);
  * lookup_table_read (kernel/util/lookup_table.h): x saturated, scaled by 31, linear between floor and the
    next node: node i is read at i/31, so nodes 0 (computed at 1e−4) sit at 0; the 2D read is linear in μ
    between two rows each read linearly in r.
Here the nodes are our quadrature at Blender's nodes (`ggx_E_node`, `ggx_Eavg_node`: error ≤ ERROR_BOUND = 1e−6;
Ē by Gauss–Legendre on μ pieces graded towards 0, converged to 1e−15), read as Blender reads them
(`ggx_E_table`, `ggx_Eavg_table`), in `multi_ggx_albedo`. Measured once against Blender 5.0's compiled-in table
(its numbers are not in this repository): |ours − Blender's| ≤ 9.9e−7 over the 1024 E nodes (rms 3.7e−7), ≤ 6e−7
over the 32 Ē nodes — the table's own 6-decimal printing, so Blender's interpolated E_t is ours to 1e−6 (1.7e−6 relative) and
a(μ) to 4e−6 relative: that bounds what a render can say about this reading. With the table exact the
multiplicative form is Kulla–Conty's additive albedo, c E + c² Ē (1 − E)/(1 − c(1 − Ē)): fredholm's
compensated_conductor at n = k = 0 with tint c (brdfs/compensated_conductor.py, to its own table's bound). Blender
differs from it by its table's interpolation only: at c = 1, a = E/E_t is 1 − 0.3 % at μ = 0.02 for α = 0.3 (and
−5.7 % at α = 0.01), within 3e−4 of 1 for μ ≥ 0.3; mixed over a probe's facets (bsdf_furnace's icosphere) the
difference from the exact-E reading is ≤ 0.12 % and changes sign between probes. The Metallic BSDF's MULTI_GGX
(F_ss from an F82 fit of the conductor, fresnel_conductor_Fss) is not derived here.

Diffuse BSDF, roughness σ > 0 (intern/cycles/kernel/closure/bsdf_oren_nayar.h; svm/closure.h for the node):
  * below Roughness 1e-5 the node sets up Lambert (diffuse_roughness_is_almost_zero), above it Oren–Nayar with
    σ = saturate(Roughness) and the closure's weight w = the Color input (the node's closure weight), the colour
    c = saturate(Color) passed to the closure as well;
  * f cos θ_l = w cos θ_l [a + b s/t + M (1 − E(μ_v))(1 − E(μ_l))] (bsdf_oren_nayar_get_intensity): Fujii's
    improved Oren–Nayar, a = 1/(π + σ(π/2 − 2/3)), b = σa, s = ω_l·ω_v − μ_l μ_v, t = max(μ_l, μ_v) where
    s > 0 and 1 elsewhere — fredholm's oren_nayar (brdfs/oren_nayar.py) with A = a, B = b, so its closed form
    E(μ) = aπ + b G(μ) (bsdf_oren_nayar_G is the same G) is the single-scattering albedo;
  * plus a multiple-scattering lobe after OpenPBR's energy-preserving Oren–Nayar (EON: Portsmouth, Kutz & Hill,
    JCGT 2025): M = (1/π) c² Ē/(1 − Ē)/(1 − c(1 − Ē)), with Blender's Ē = aπ + b(2π − 5.6)/3
    (bsdf_oren_nayar_param), not in fredholm's oren_nayar.
Blender's Ē is exact: 2∫₀¹ G(μ) μ dμ = 2π/3 − 28/15 = (2π − 5.6)/3 (G's four terms integrate elementarily over
θ: π/6 − 2/9, −2/15, (2/3)(π/4 − 8/15), −2/9; tests/test_cycles_models.py checks it by quadrature), so
Ē = 2∫₀¹ E(μ) μ dμ, the cosine-weighted mean of E, and the lobe integrates over ω_l to
∫ M (1 − E(μ_v))(1 − E(μ_l)) μ_l dω_l = π M (1 − E(μ_v))(1 − Ē). The directional albedo in closed form:
    a(μ) = w [E(μ) + c² Ē (1 − E(μ))/(1 − c(1 − Ē))]
(at c = w = 1 exactly 1: the lobe's whole purpose). Read literally the lobe carries c² inside M and the weight w
= c outside it, c³ in all, where EON's own lobe carries c² (ρ_ms of the paper): the render decides between the
two readings (tests/test_cycles_models.py, test_cycles_render.py), and `oren_nayar_albedo` takes the lobe's power of c.

Glass BSDF, Roughness 0 (svm/closure.h, CLOSURE_BSDF_MICROFACET_GGX_GLASS_ID; closure/bsdf_microfacet.h): one
closure of α = 0 (a singular reflection and refraction) with the generalized-Schlick Fresnel at f0 = F0(η), f90 = 1
and exponent −η, which Cycles reads as the exact dielectric Fresnel of η (fresnel_dielectric); reflection tint =
transmission tint = Color; IOR η from outside, 1/η on a back face. White, thin film 0: R + T = 1 at every
interface, no radiance lost. In a furnace a closed lossless object is invisible whatever its shape (every path
from the probe leaves to the environment of radiance L_env, with weight R or T at each event summing to 1; the
η² radiance factor of entering cancels on leaving), so the flat-faceted icosphere sent, its edges and the probe
footprints included, sees L_env everywhere: `albedo` returns 1 for it, the ratio of leaving radiance to L_env
(not the facet's own directional albedo: cycles.py sends this node only on the closed mesh). Truncation at 1024
bounces: on the sphere the internal angle is invariant, so a path with n > 1025 events has reflected internally
1024 times with F ≤ F(μ = 0.02) = 0.89 at the grazing probe (η = 1.5): weight < 1e-50; the facets perturb
that angle by about their size (0.06 rad), not towards a trapped path.

Glass BSDF, distribution GGX, Roughness > 0 (the same closure and Fresnel; closure/bsdf_microfacet.h
bsdf_microfacet_eval): α = saturate(Roughness)², GGX D, the height-correlated G₂ with the exact Λ, F the exact
dielectric Fresnel at ω_view·h, reflection F D G₂/(4 μ_view) and refraction (1 − F) D G₂ η²|h·ω_v||h·ω_l| /
(μ_view |η ω_l + ω_v|²) per cos θ_l, with η relative to the view's side (1/η from a back face), reflection and
transmission tint = Color, no energy compensation under GGX (only MULTI_GGX_GLASS applies the ggx_glass_E
tables). That is Walter's BTDF (fredholm's rough_dielectric, brdfs/rough_dielectric.py) times e², e the light
side's index over the view side's: Cycles transports radiance without the 1/e² scaling across the interface. Its
directional albedo is therefore the quadrature of rough_dielectric's lobe weights without the 1/e² of the refracted
ones — rough_dielectric.power_albedo at α = Roughness² (error ≤ 1e-6), on each side of the disk (μ < 0: from
below), times the tint. (Blender's eval does not reject refraction pairs whose generalized half vector faces away,
a TODO in its source; integrated over all pairs that eval would give 1.04 at μ = 0.5, α = 0.3, η = 1.5 instead of
0.948; the render agrees with the valid pairs only: tests/test_cycles_render.py.)
"""

from __future__ import annotations

import functools

import numpy as np

from brdfs import conductor, microfacet, mirror, oren_nayar, rough_dielectric

from .base import NotTranslatable

# the quadrature's error bound on a(μ) (brdfs/microfacet.py; asserted at the hardest μ in tests/test_cycles_models.py)
ERROR_BOUND = microfacet.ERROR_BOUND


# Blender's diffuse_roughness_is_almost_zero: below this Roughness the Diffuse node is Lambert
DIFFUSE_ROUGHNESS_MIN = 1e-5
# the power of the colour in the Oren–Nayar multiple-scattering lobe: c² in the lobe times the weight c
# (Blender's source read literally; the render agrees: tests/test_cycles_render.py)
OREN_NAYAR_MS_POWER = 3


def oren_nayar_AB(sigma: float) -> tuple[float, float]:
    """Fujii's a, b of Blender's Oren–Nayar at σ (saturated)."""
    s = min(max(float(sigma), 0.0), 1.0)
    a = 1.0 / (np.pi + s * (np.pi / 2 - 2.0 / 3.0))
    return a, s * a


def oren_nayar_mean_albedo(sigma: float) -> float:
    """Ē = aπ + b(2π − 5.6)/3, Blender's constant, which is 2∫₀¹ E(μ) μ dμ exactly."""
    a, b = oren_nayar_AB(sigma)
    return a * np.pi + b * (2 * np.pi - 5.6) / 3


def oren_nayar_single(sigma: float, mu: float) -> float:
    """E(μ) = aπ + b G(μ), the single-scattering albedo (fredholm's oren_nayar closed form at A = a, B = b)."""
    a, b = oren_nayar_AB(sigma)
    return float(a * np.pi + b * oren_nayar.G(mu))


def oren_nayar_albedo(color, sigma: float, mu: float, power: int | None = None) -> np.ndarray:
    """a(μ) per channel of Blender's Oren–Nayar (module docstring): w [E(μ) + c^(power−1) Ē (1 − E(μ))/(1 −
    c(1 − Ē))] with w = c = the saturated colour; power 3 is Blender's source read literally, 2 EON's lobe."""
    power = OREN_NAYAR_MS_POWER if power is None else power
    c = np.clip(np.asarray(color, np.float64), 0.0, 1.0)
    e, m = oren_nayar_single(sigma, mu), oren_nayar_mean_albedo(sigma)
    return c * e + c ** power * m * (1 - e) / (1 - c * (1 - m))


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


# Blender's Beckmann Λ is 0 where α² tan²θ < BECKMANN_LAMBDA_CUT (bsdf_lambda_from_sqr_alpha_tan_n)
BECKMANN_LAMBDA_CUT = 0.39


def beckmann_lambda(alpha: float):
    """Blender's Beckmann Λ(ω) at α (Walter et al. 2007's rational fit, cut to 0: module docstring), a function
    of directions (..., 3) in the local frame, for microfacet.single_scatter_albedo."""
    a2 = float(alpha) ** 2

    def lam(w):
        z2 = np.asarray(w, np.float64)[..., 2] ** 2
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            s = a2 * np.maximum(1 / z2 - 1, 0.0)
            a = 1 / np.sqrt(s)
            v = ((0.396 * a - 1.259) * a + 1) / ((2.181 * a + 3.535) * a)
        return np.where(s < BECKMANN_LAMBDA_CUT, 0.0, v)
    return lam


def beckmann_cut_cosine(alpha: float) -> float:
    """cos θ of the cut, α² tan²θ = 0.39: the light-side kink of G₂."""
    return float(alpha) / float(np.sqrt(float(alpha) ** 2 + BECKMANN_LAMBDA_CUT))


@functools.lru_cache(maxsize=4096)
def _beckmann_albedo(alpha: float, n: float, k: float, mu: float) -> float:
    kink = float(np.sqrt(1 - n * n)) if k == 0 and 0 < n < 1 else None   # F's kink (brdfs/conductor.py)
    return microfacet.single_scatter_albedo(microfacet.BECKMANN, alpha, mu,
                                            lambda c: microfacet.fresnel_conductor(c, n, k), kink=kink,
                                            lam=beckmann_lambda(alpha), light_kink=beckmann_cut_cosine(alpha))


def beckmann_sampled_albedo(alpha: float, n: float, k: float, mu: float) -> float:
    """The expectation of Blender's Beckmann sampling weight eval/pdf under its exact visible-normal sampler
    (the furnace's estimator with the background light disabled): a(μ) (1 + Λ_fit(μ))/(1 + Λ_exact(μ))."""
    wo = np.array([np.sqrt(max(0.0, 1 - mu * mu)), 0.0, mu])
    fit = float(beckmann_lambda(alpha)(wo))
    exact = float(microfacet.lam(microfacet.BECKMANN, alpha, wo))
    return _beckmann_albedo(alpha, n, k, mu) * (1 + fit) / (1 + exact)


@functools.lru_cache(maxsize=4096)
def _glass_albedo(alpha: float, eta: float, mu: float) -> float:
    return float(np.asarray(rough_dielectric.power_albedo(1.0, (alpha, eta), mu)).ravel()[0])


@functools.lru_cache(maxsize=4096)
def _glossy_albedo(distribution: str, alpha: float, mu: float) -> float:
    """The single-scattering albedo with F ≡ 1 (Blender's Glossy BSDF): GGX with the exact Λ, Beckmann with
    Blender's fitted Λ and its cut as a light-side breakpoint."""
    if distribution == "GGX":
        return microfacet.single_scatter_albedo(microfacet.GGX, alpha, mu)
    return microfacet.single_scatter_albedo(microfacet.BECKMANN, alpha, mu, lam=beckmann_lambda(alpha),
                                            light_kink=beckmann_cut_cosine(alpha))


@functools.lru_cache(maxsize=4096)
def _refraction_albedo(alpha: float, eta: float, mu: float) -> float:
    return float(np.asarray(rough_dielectric.transmission_albedo(1.0, (alpha, eta), mu, fresnel=False)).ravel()[0])


def albedo(node: dict, mu: float, alpha_of=metallic_alpha) -> np.ndarray:
    """a(μ) per channel of one Cycles shader node of the job (NotTranslatable where Blender's definition is
    not pinned here). ``alpha_of`` maps the node's Roughness to α (Blender's: metallic_alpha; a test plants a
    wrong one)."""
    kind = node["node"]
    if kind == "glossy" and node["distribution"] == "MULTI_GGX" and 0.0 < mu <= 1.0:
        return multi_ggx_albedo(node["color"], node["roughness"], float(mu))
    if kind == "refraction" and node["distribution"] == "GGX" and node["roughness"] > 0.0 and 0.0 < abs(mu) <= 1.0:
        a = alpha_of(node["roughness"])
        return np.asarray(node["color"], np.float64) * _refraction_albedo(a, float(node["ior"]), float(mu))
    if kind == "glass" and node["distribution"] == "GGX" and node["roughness"] > 0.0 \
            and node.get("thin_film", 0.0) == 0.0 and 0.0 < abs(mu) <= 1.0:
        a = alpha_of(node["roughness"])
        return np.asarray(node["color"], np.float64) * _glass_albedo(a, float(node["ior"]), float(mu))
    if not 0.0 < mu <= 1.0:
        raise NotTranslatable(f"a probe sees the back of a {node['node']} surface (cos θ_o = {mu:.3g})")
    if kind == "diffuse" and node["roughness"] < DIFFUSE_ROUGHNESS_MIN:
        return np.asarray(node["color"], np.float64)
    if kind == "diffuse":
        return oren_nayar_albedo(node["color"], node["roughness"], mu)
    if kind == "glass" and node["roughness"] == 0.0 and all(c == 1.0 for c in node["color"]) \
            and node.get("thin_film", 0.0) == 0.0:
        return np.ones(3)
    if kind == "fresnel_mix" and node["roughness"] == 0.0:
        # F δ_reflect + (1 − F) δ_refract, weights summing to 1 at every event: the lossless glass
        return np.ones(3)
    if kind == "glossy" and node["distribution"] in ("GGX", "BECKMANN") and node["roughness"] == 0.0:
        return np.asarray(node["color"], np.float64)   # singular, F ≡ 1: the sample H = N of weight 1
    if kind == "glossy" and node["distribution"] in ("GGX", "BECKMANN"):
        a = alpha_of(node["roughness"])
        return np.asarray(node["color"], np.float64) * _glossy_albedo(node["distribution"], a, float(mu))
    if kind == "metallic" and node["distribution"] in ("GGX", "BECKMANN") and node["fresnel"] == "PHYSICAL_CONDUCTOR" \
            and node.get("thin_film", 0.0) == 0.0 and node["roughness"] == 0.0:
        # singular: the sample H = N weighted by the exact conductor Fresnel (fredholm's mirror)
        return node["weight"] * np.array([float(np.ravel(mirror.albedo(1.0, (float(n), float(k)), float(mu)))[0])
                                          for n, k in zip(node["ior"], node["extinction"])])
    if kind == "metallic" and node["distribution"] in ("GGX", "BECKMANN") \
            and node["fresnel"] == "PHYSICAL_CONDUCTOR" and node.get("thin_film", 0.0) == 0.0:
        a = alpha_of(node["roughness"])
        one = _conductor_albedo if node["distribution"] == "GGX" else _beckmann_albedo
        return node["weight"] * np.array([one(a, float(n), float(k), float(mu))
                                          for n, k in zip(node["ior"], node["extinction"])])
    raise NotTranslatable(f"the albedo of Cycles' {kind} node is not derived")


# ---------------------------------------------------------------------------------------------------------------
# Multiscatter GGX (distribution MULTI_GGX): Blender's albedo tables computed here from their definition
# (module docstring, "Glossy BSDF, distribution Multiscatter GGX"). Blender's own numbers are not used.

# the table's size along each axis (Roughness and μ), its clamp of the nodes (cycles_precompute.cpp)
GGX_TABLE_SIZE = 32
GGX_TABLE_MIN = 1e-4
# BSDF_ROUGHNESS_SQ_THRESH (svm/types.h): below α_x α_y = 2e-10 the closure is singular (sample H = N, weight F)
ROUGHNESS_SQ_THRESH = 2e-10
# 2∫₀¹ E(μ) μ dμ: Gauss–Legendre on pieces of μ graded towards 0, where E of a rough GGX rises steeply
_EAVG_BREAKS = (0.0, 1e-3, 1e-2, 0.05, 0.2, 0.5, 1.0)
_EAVG_NODES = 16


def ggx_table_coordinate(i: int) -> float:
    """The value (Roughness or μ) at which Blender computes node i: clamp(i/31, 1e-4, 1). The lookup places node
    i at i/31, so node 0 is computed at 1e-4 and read at 0."""
    return min(max(i / (GGX_TABLE_SIZE - 1), GGX_TABLE_MIN), 1.0)


def _singular(rough: float) -> bool:
    return (rough * rough) ** 2 <= ROUGHNESS_SQ_THRESH


@functools.lru_cache(maxsize=2048)
def ggx_E_node(i: int, j: int) -> float:
    """ggx_E at Roughness node i, μ node j: the F = 1 single-scattering GGX albedo at α = r_i², μ_j (our
    quadrature, error ≤ ERROR_BOUND), saturated to [0, 1]; 1 where α is singular (node 0: α = 1e-8)."""
    r, mu = ggx_table_coordinate(i), ggx_table_coordinate(j)
    if _singular(r):
        return 1.0
    return min(max(microfacet.single_scatter_albedo(microfacet.GGX, r * r, mu), 0.0), 1.0)


@functools.lru_cache(maxsize=64)
def ggx_Eavg_node(i: int) -> float:
    """ggx_Eavg at Roughness node i: 2∫₀¹ E(μ) μ dμ of the same albedo (μ uniform in Blender's precomputation),
    saturated; 1 where singular."""
    r = ggx_table_coordinate(i)
    if _singular(r):
        return 1.0
    x, w = np.polynomial.legendre.leggauss(_EAVG_NODES)
    tot = 0.0
    for a, b in zip(_EAVG_BREAKS[:-1], _EAVG_BREAKS[1:]):
        for xi, wi in zip(x, w):
            mu = a + (b - a) * (xi + 1) / 2
            tot += (b - a) / 2 * wi * 2 * mu * microfacet.single_scatter_albedo(microfacet.GGX, r * r, mu)
    return min(max(tot, 0.0), 1.0)


def lookup_table_read(x: float, node) -> float:
    """Blender's lookup_table_read (kernel/util/lookup_table.h) over node(index): x saturated and scaled to
    [0, 31], linear between floor(x) and the next node (clamped at the last)."""
    x = min(max(float(np.float32(x)), 0.0), 1.0) * (GGX_TABLE_SIZE - 1)
    i = min(int(x), GGX_TABLE_SIZE - 1)
    t = x - i
    d0 = node(i)
    return d0 if t == 0.0 else (1 - t) * d0 + t * node(min(i + 1, GGX_TABLE_SIZE - 1))


def ggx_E_table(rough: float, mu: float) -> float:
    """E as Cycles reads it: lookup_table_read_2D(rough, μ), linear in μ between rows of linear-in-rough reads."""
    return lookup_table_read(mu, lambda j: lookup_table_read(rough, lambda i: ggx_E_node(i, j)))


def ggx_Eavg_table(rough: float) -> float:
    return lookup_table_read(rough, ggx_Eavg_node)


def multi_ggx_albedo(color, roughness: float, mu: float, table=None) -> np.ndarray:
    """a(μ) per channel of Cycles' Glossy BSDF, Multiscatter GGX, Color c, at Roughness r (module docstring):
    c E(μ) (1 + F_ms (1 − E_t)/E_t), E the single-scattering albedo at α = r², E_t = the table read at (r, μ),
    F_ms = c Ē_t/(1 − c(1 − Ē_t)). ``table`` = (E_t(r, μ), Ē_t(r)) replaces Blender's reading (a test plants
    the exact E there)."""
    c = np.maximum(np.asarray(color, np.float64), 0.0)
    r = min(max(float(roughness), 0.0), 1.0)
    e = 1.0 if _singular(r) else float(_conductor_albedo(r * r, 0.0, 0.0, float(mu)))
    et, eavg = (ggx_E_table(r, mu), ggx_Eavg_table(r)) if table is None else table(r, mu)
    fms = c * eavg / (1 - c * (1 - eavg))
    return c * e * (1 + fms * (1 - et) / et)
