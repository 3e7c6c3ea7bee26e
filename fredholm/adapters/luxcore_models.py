r"""LuxCore's own materials (LuxCore 2.11), as float64 functions of what a furnace probe needs.

The LuxCore adapter judges a LuxCore material against LuxCore's definition of it, not against fredholm's model of
the same name where the two differ. `albedo(spec, μ)` is what a furnace probe of a convex object reads over L_env
at cos θ_o = μ, per RGB channel, for one material of the job (luxcore.py `material_lines` writes them). The
definitions are read from LuxCore's source (repository LuxCoreRender/LuxCore, src/slg/...; the branch for_v2.10,
whose materials, Fresnel textures, microfacet helpers, lights and path tracer are the files of pyluxcore 2.11's
release line as far as this reading goes: the renders below decide where a reading could be wrong).

matte (src/slg/materials/matte.cpp): Lambert, kd/π: a(μ) = kd.

glass (src/slg/materials/glass.cpp, src/slg/textures/fresnel/fresneltexture.cpp, parsematerials.cpp): a delta
BSDF. Reflection weight kr·F(cos θ), transmission kt·(1 − F(cos θ_t))·η_ratio² with F the exact unpolarized
dielectric Fresnel reflectance (FresnelTexture::CauchyEvaluate → FrDiel2, total internal reflection 1) and η_ratio
= n_outside/n_inside on entering, its inverse on leaving (the camera path's radiance scaling); the lobe is picked
with probability clamp(T/(R + T), 1/4, 3/4) and divided by it (unbiased). F at θ_t from the other side equals F at
θ_i, so with kr = kt = 1 the two weights sum to 1 up to the η² factors, which cancel between entering and leaving
along any path from outside to outside: a closed glass mesh is lossless, and in a white furnace every probe sees
L_env (a(μ) = 1 as a per-probe value: it is the closed-object argument, not single scattering). Dispersion
(cauchyb) and thin film are off unless defined; the adapter defines neither. What does not hold exactly: the path
is cut at path.pathdepth (the adapter sends 1024 for an unbounded case: a path still inside then has met the
surface a thousand times, each time leaving with probability 1 − F; not measured separately, the render of
tests/test_luxcore_models.py shows no loss), and the roulette from depth 3 (unbiased).

roughmatte (src/slg/materials/roughmatte.cpp; sigma's default 0 in parsematerials.cpp): the original Oren–Nayar
qualitative model (Oren & Nayar, SIGGRAPH 1994), σ used as it is given (no degree conversion: a number in radians),
  f = kd/π (A + B max(0, cos(φ_i − φ_o)) sin θ_i sin θ_o / max(cos θ_i, cos θ_o)),
  A = 1 − σ²/(2(σ² + 0.33)),  B = 0.45 σ²/(σ² + 0.09),
sampled cosine-weighted with the matching pdf (Evaluate and Sample agree). fredholm's oren_nayar is Fujii's form
(A = 1/(π + (π/2 − 2/3)σ), B = σA, with the term cos Δφ sin θ_i sin θ_o kept negative where cos Δφ < 0): another
model at the same σ. Its directional albedo in closed form (derived here): the azimuth integral of
max(0, cos Δφ) is 2, and with c = cos θ_i and s_o = sin θ_o, ∫ sin θ_i c/max(c, μ) sin θ_i dc splits at c = μ:
  a(μ) = kd [A + (2B/π) s_o ((1 − s_o³)/(3μ) + π/4 − (μ s_o + arcsin μ)/2)],  a(1) = kd A;
checked against a float64 quadrature of the definition as read (`roughmatte_albedo_quadrature`) at grazing μ and
σ = 1 in tests/test_luxcore_models.py. LuxCore drops the B term where sin θ < 1e-4 (a solid angle of 3e-8 sr:
below 1e-8 in a).

metal2 (src/slg/materials/metal2.cpp; the Schlick distribution in src/slg/materials/material.cpp; the Fresnel
in fresneltexture.cpp), isotropic (uroughness = vroughness = u), as read:
  * roughness r = u·v = u², D = r/(π (cos²θ_h r + 1 − cos²θ_h)²) (SchlickDistribution_D, anisotropy 0): GGX with
    α = u (u is not squared again);
  * masking: the separable product G = G₁(ω_i) G₁(ω_o) of Schlick's G₁(c) = c/(c(1 − r) + r), r = u² (not Smith's
    GGX G₁, and not height-correlated);
  * Fresnel: FresnelTexture::GeneralEvaluate(n, k, ω_o·h), n and k each clamped to ≥ 0.001 (so k = 0 is sent as
    0.001): FrFull with an approximate complex cos θ_t, Re √(1 − sin²θ/η²)-like from (cos²t + √(cos⁴t + (2k²sin²t)²))/2
    — exact for k = 0 (the real dielectric Fresnel), an approximation of the conductor's for k > 0
    (`general_fresnel` writes it as read);
  * Evaluate: f cos θ_i = D G F/(4 cos θ_o), pdf D/(4 ω_o·h), zero below the geometric horizon (bsdf.cpp);
  * Sample: SchlickDistribution_SampleH draws cos²θ_h = u₀/(r(1 − u₀) + u₀), i.e. h with density D cos θ_h (GGX's
    usual), but reports pdf D; the weight it returns is (D/pdf) G F (ω_o·h)/cos θ_o = G F (ω_o·h)/cos θ_o, which
    is f cos θ_i over the true density times cos θ_h. So BSDF sampling alone converges to ∫ f cos θ_i cos θ_h
    dω_i, and light sampling (Evaluate) to ∫ f cos θ_i dω_i.
  The path tracer combines both with the power heuristic (src/slg/engines/pathtracer.cpp: DirectLightSampling and
  the escaped ray's env weight), both weights computed with the same reported pdfs, so they sum to 1 per
  direction; the constant environment is sampled uniformly over the sphere, pdf 1/(4π), with one light
  (src/slg/lights/constantinfinitelight.cpp, visibility map cache off: the adapter sets it). A furnace probe of a
  convex metal2 object therefore reads the *mixture*
    a(μ) = ∫ f cos θ_i [w_L + (1 − w_L) cos θ_h] dω_i,  w_L = p_L²/(p_L² + p_B²), p_L = 1/(4π), p_B = D/(4 ω_o·h),
  not ∫ f cos θ_i dω_i: `metal2_albedo(..., candidate="luxcore")` (the reading) against candidate="evaluate" (a
  consistent pdf); a render decides between them (tests/test_luxcore_models.py). Both are float64 quadratures over
  microfacet normals (brdfs/microfacet.py's normal_rule over the normals whose reflection leaves above the
  horizon), error measured against a refined rule at grazing μ and large u.
  fredholm's conductor is GGX with the height-correlated Smith G₂ and the exact conductor Fresnel: another model.

roughglass (src/slg/materials/roughglass.cpp): not derived (the adapter refuses it): its transmission lobe has
the same Schlick sampling with the cos θ_h mismatch, a lobe choice of 1/2 with a pdf that scales the reflected
and transmitted parts differently in Evaluate and Sample, and η² radiance factors that this reading has not
reduced to one albedo of the disk's two sides.
"""

from __future__ import annotations

import functools

import numpy as np

from brdfs import microfacet

from .base import NotTranslatable

# LuxCore's lower clamp of metal2's n and k (Metal2Material: Clamp(.001f))
NK_FLOOR = 0.001
# the constant environment's light-sampling pdf: uniform over the sphere (ConstantInfiniteLight::Illuminate)
ENV_PDF = 1.0 / (4.0 * np.pi)
# the metal2 quadrature's error bound on a(μ) (asserted against a refined rule in tests/test_luxcore_models.py)
ERROR_BOUND = 1e-6
METAL2_CANDIDATES = ("luxcore", "evaluate")


def oren_nayar_AB(sigma: float) -> tuple[float, float]:
    """roughmatte's A and B of σ (LuxCore's, σ as given)."""
    s2 = float(sigma) ** 2
    return 1.0 - s2 / (2.0 * (s2 + 0.33)), 0.45 * s2 / (s2 + 0.09)


def roughmatte_albedo(kd, sigma: float, mu: float) -> np.ndarray:
    """a(μ) of LuxCore's roughmatte in closed form (see the module docstring)."""
    A, B = oren_nayar_AB(sigma)
    mu = float(mu)
    so = np.sqrt(max(0.0, 1.0 - mu * mu))
    t = (1.0 - so ** 3) / (3.0 * mu) + np.pi / 4 - (mu * so + np.arcsin(mu)) / 2
    return np.asarray(kd, np.float64) * (A + 2.0 * B / np.pi * so * t)


def roughmatte_albedo_quadrature(sigma: float, mu: float, n: int = 400) -> float:
    """a(μ)/kd of roughmatte by float64 Gauss–Legendre quadrature of the definition as read, f cos θ_i over the
    hemisphere (θ_i split at θ_o, where max(cos θ_i, cos θ_o) changes branch; φ split at ±π/2, where
    max(0, cos Δφ) has its kink): an independent check of the closed form."""
    A, B = oren_nayar_AB(sigma)
    mu = float(mu)
    so = np.sqrt(max(0.0, 1.0 - mu * mu))
    x, w = np.polynomial.legendre.leggauss(n)

    def rule(a, b):
        return (a + b) / 2 + (b - a) / 2 * x, (b - a) / 2 * w

    c = np.concatenate([rule(0.0, mu)[0], rule(mu, 1.0)[0]])
    wc = np.concatenate([rule(0.0, mu)[1], rule(mu, 1.0)[1]])
    ph = np.concatenate([rule(-np.pi / 2, np.pi / 2)[0], rule(np.pi / 2, 3 * np.pi / 2)[0]])
    wp = np.concatenate([rule(-np.pi / 2, np.pi / 2)[1], rule(np.pi / 2, 3 * np.pi / 2)[1]])
    C, P = np.meshgrid(c, ph, indexing="ij")
    si = np.sqrt(1.0 - C * C)
    f = (A + B * np.maximum(0.0, np.cos(P)) * si * so / np.maximum(C, mu)) / np.pi
    return float(np.einsum("ij,i,j->", f * C, wc, wp))


def general_fresnel(n: float, k: float, cosi):
    """FresnelTexture::GeneralEvaluate(η = n, k, cos θ_i) for cos θ_i > 0 (light from outside), as read:
    sin²θ_t = sin²θ_i/n², cos²θ_t = 1 − sin²θ_t, a = 2k² sin²θ_t, c = √((cos²θ_t + √(cos⁴θ_t + a²))/2), then
    FrFull(cos θ_i, c, n, k) = (R_par + R_perp)/2 with
    R_par = ((n² + k²)cos²θ_i + c² − 2n cos θ_i c)/(… + 2n cos θ_i c),
    R_perp = ((n² + k²)c² + cos²θ_i − 2n cos θ_i c)/(… + 2n cos θ_i c); sin²θ_t is not clipped at 1."""
    ci = np.asarray(cosi, np.float64)
    st2 = np.maximum((1.0 - ci * ci) / (n * n), 0.0)   # Spectrum::Clamp() is [0, ∞): cos²θ_t < 0 for n < 1
    ct2 = 1.0 - st2
    a = 2.0 * k * k * st2
    c = np.sqrt((ct2 + np.sqrt(ct2 * ct2 + a * a)) / 2.0)
    nk = n * n + k * k
    x = 2.0 * ci * c * n
    par = (nk * ci * ci + c * c - x) / (nk * ci * ci + c * c + x)
    perp = (nk * c * c + ci * ci - x) / (nk * c * c + ci * ci + x)
    # each ratio lies in [0, 1] ((n² + k²)x² + y² ≥ 2nxy), so metal2's F.Clamp(0, 1) (whose result it discards)
    # changes nothing
    return (par + perp) / 2.0


def schlick_G1(r: float, c):
    c = np.abs(np.asarray(c, np.float64))
    return c / (c * (1.0 - r) + r)


def metal2_albedo(u: float, n: float, k: float, mu: float, candidate: str = "luxcore", n_t: int = 64,
                  n_phi: int = 32, fresnel=general_fresnel) -> float:
    """a(μ) of isotropic metal2 (uroughness = vroughness = u; n, k as sent, clamped as LuxCore does) in a white
    furnace under LuxCore's path tracer: candidate "luxcore" is the reading (the MIS mixture of the module
    docstring), "evaluate" ∫ f cos θ_i dω_i. Over microfacet normals, dω_i = 4 (ω_o·h) dω_h:
    a = ∫ D G F (ω_o·h)/μ · W(h) dω_h over the h whose mirror direction leaves above the horizon."""
    if candidate not in METAL2_CANDIDATES:
        raise ValueError(f"candidate {candidate!r} is not one of {METAL2_CANDIDATES}")
    u = min(max(float(u), 1e-9), 1.0)
    n, k = max(float(n), NK_FLOOR), max(float(k), NK_FLOOR)
    r = u * u
    mu = float(mu)
    wo = np.array([np.sqrt(max(0.0, 1 - mu * mu)), 0.0, mu])
    m, W = microfacet.normal_rule(u, mu, microfacet.reflect_top(mu), (), n_t, n_phi)
    om = m @ wo
    wiz = 2 * om * m[:, 2] - mu
    ok = (om > 0) & (wiz > 0)
    d = microfacet.D(microfacet.GGX, u, m)
    with np.errstate(invalid="ignore", divide="ignore"):
        g = np.where(ok, d * schlick_G1(r, wiz) * schlick_G1(r, mu) * fresnel(n, k, np.clip(om, 0, 1)) * om / mu,
                     0.0)
        if candidate == "luxcore":
            pb = d / (4.0 * om)
            wl = ENV_PDF ** 2 / (ENV_PDF ** 2 + pb * pb)
            g = g * np.where(ok, wl + (1.0 - wl) * m[:, 2], 0.0)
    return float(np.sum(g * W))


@functools.lru_cache(maxsize=4096)
def _metal2(u, n, k, mu, candidate):
    return metal2_albedo(u, n, k, mu, candidate)


def albedo(spec: dict, mu: float, metal2_candidate: str = "luxcore") -> np.ndarray:
    """a(μ) per channel of one LuxCore material of the job (`spec`: luxcore.material_spec's dict)."""
    if not 0.0 < mu <= 1.0:
        raise NotTranslatable(f"a probe sees the back of a LuxCore {spec['type']} surface (cos θ_o = {mu:.3g})")
    kind = spec["type"]
    if kind == "matte":
        return np.asarray(spec["kd"], np.float64)
    if kind == "glass":
        return np.ones(3)
    if kind == "roughmatte":
        return roughmatte_albedo(spec["kd"], spec["sigma"], mu)
    if kind == "metal2":
        return np.array([_metal2(float(spec["uroughness"]), float(n), float(k), float(mu), metal2_candidate)
                         for n, k in zip(spec["n"], spec["k"])])
    raise NotTranslatable(f"the albedo of LuxCore's {kind} is not derived")
