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
with probability clamp(T/(R + T), 1/4, 3/4) and divided by it (no change in expectation). F at θ_t from the other side equals F at
θ_i, so with kr = kt = 1 the two weights sum to 1 up to the η² factors, which cancel between entering and leaving
along any path from outside to outside: a closed glass mesh is lossless, and in a white furnace every probe sees
L_env (a(μ) = 1 as a per-probe value: it is the closed-object argument, not single scattering). Dispersion
(cauchyb) and thin film are off unless defined; the adapter defines neither. What does not hold exactly: the path
is cut at path.pathdepth (the adapter sends 1024 for an unbounded case: a path still inside then has met the
surface a thousand times, each time leaving with probability 1 − F; not measured separately, the render of
tests/test_luxcore_models.py shows no loss), and LuxCore's roulette from depth 3 (survival clamp(throughput,
cap, 1), the survivor's weight divided by it).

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

roughglass (src/slg/materials/roughglass.cpp; the Schlick distribution in material.cpp; CauchyEvaluate and FrDiel2
in fresneltexture.cpp; BSDF::Evaluate and Sample in src/slg/bsdf/bsdf.cpp), isotropic (u = v), kr = kt, exterior
index 1 on the geometric normal's side, interior η behind it, as read for the camera path (eye direction E, light
direction L, local frame of the geometric normal: no shading normals are sent, and LuxCore does not flip the frame
to face the ray):
  * D and G as metal2's (GGX with α = u; Schlick's separable G₁(|L_z|) G₁(|E_z|), r = u²); lobe pick ½ each;
  * Fresnel: CauchyEvaluate(η, cos θ), the side taken from the sign of cos θ (the exact dielectric Fresnel FrDiel2,
    1 at total internal reflection);
  * Evaluate, L_z E_z < 0 (transmitted): e = n_L/n_E, h = ±(e L + E) with h_z > 0, f cos θ_L = |L·h||E·h| D G (1 −
    F(L·h))/(|E_z| |eL + E|²) — Walter's BTDF with its n_E²/(…)² radiance factor —, pdfW = ½ D |L·h| e²/|eL + E|²;
    L_z E_z > 0 (reflected): h = normalize(L + E) with h_z > 0, f cos θ_L = D G F(E·h)/(4|E_z|), pdfW = ½
    D/(4|L·h|). Neither branch checks that h is a physical half vector (|·| on both cosines), so Evaluate is
    non-zero where Walter's f is 0; BSDF::Evaluate zeroes |L_z| or |E_z| below 1e-4 (DEFAULT_COS_EPSILON_STATIC);
  * Sample: h from SchlickDistribution_SampleH (density D cos θ_h, reported pdf D, as metal2); transmitted (½): e' =
    n_E/n_L, refraction of E about h (rejected at total internal reflection; the side of the result is not checked),
    pdfW = ½ D |L·h|/(e' E·h + L·h)² (the refraction Jacobian), weight G |E·h| (1 − F(L·h))/(½ |E_z|): f cos
    θ_L/pdfW times (n_L/n_E)², i.e. *without* the η² radiance factor that Evaluate has; reflected (½): mirror about
    h, rejected below the horizon or within 1e-4 of it, pdfW = ½ D/(4|E·h|), weight G |E·h| F(E·h)/(½ |E_z|)
    (consistent with Evaluate up to the cos θ_h mismatch).
The path tracer combines them as for metal2 (power heuristic, p_L = 1/(4π), the same reported pdfs on both sides),
so a probe of a plane at E (a plane cannot see itself: one scattering event, then the environment) reads
  a(E) = ∫_S² f_Eval(L) cos θ_L w_L(L) dω_L + E_h,lobe[W_Sample (1 − w_L(pdfW_Sample))],
the second term over h with density D cos θ_h and the lobe pick; `roughglass_albedo(..., candidate="luxcore")`. The
disk is one single-sided mesh (normal +z, exterior above), so μ > 0 is the exterior side and μ < 0 the interior (η)
side, the tracer's convention. Both terms are float64 product Gauss–Legendre rules in coordinates about E (t = ω·E,
azimuth ψ about E): every kink of the integrands that depends on ω·E (the critical angle of both Fresnel arguments,
the sign changes of E·h and L·h, the reflected half vector's critical angle) is a cut in t, and every one in ω_z
(the horizon, the 1e-4 cut, the flip of the transmitted h, the reflected and transmitted sample's horizons) a cut in
ψ per t node, with the t where such a cut touches ψ = 0 or π cut too; the light term's peak is removed by w_L
itself. Error: below ROUGHGLASS_ERROR_BOUND = 2e-5 against twice the nodes at grazing from both sides (μ = ±0.001,
±0.02) and at the critical angle from below, u in [0.1, 1], η in [1.2, 3] (tests/test_luxcore_models.py); smaller u
or η are refused. The other candidates: "evaluate" (∫ f_Eval cos θ_L: a consistent pdf), "no_eta2" (the same without
the η² factor), "mixture_eta2" (the mixture with Sample given Evaluate's η²). A render decides
(tests/test_luxcore_models.py): the reading fits, the three others and fredholm's rough_dielectric are far off (|t|
in the tens to hundreds). A consequence of the reading: the two sides are not Walter's, a(0.02) = 1.56 above and
a(−0.02) = 1.55 below at u = 0.3, η = 1.5 (Schlick's G₁ barely masks, and Sample's transmission lacks the n_E²/n_L²
that makes ∫ f cos θ_L below 1 from the exterior).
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


def albedo(spec: dict, mu: float, metal2_candidate: str = "luxcore", roughglass_candidate: str = "luxcore") \
        -> np.ndarray:
    """a(μ) per channel of one LuxCore material of the job (`spec`: luxcore.material_spec's dict); for roughglass
    μ < 0 is a probe from the interior side (a plane's)."""
    if spec["type"] == "roughglass":
        if not (0.0 < abs(mu) <= 1.0):
            raise NotTranslatable(f"a probe grazes the LuxCore roughglass surface (cos θ_o = {mu:.3g})")
        # kr = kt = the tint: both lobes, and so a(μ), scale with it (the lobe pick and the pdfs do not see it)
        a = _roughglass(float(spec["uroughness"]), float(spec["interiorior"]), float(mu), roughglass_candidate)
        return np.asarray(spec["kt"], np.float64) * a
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


# ---------------------------------------------------------------------------------------------------------------
# roughglass (the module docstring's roughglass paragraph has the definition as read and the furnace reading)

# BSDF::Evaluate's and RoughGlassMaterial::Sample's grazing cut (DEFAULT_COS_EPSILON_STATIC)
COS_EPSILON = 1e-4
# the roughglass quadrature's error bound on a(±μ), asserted in tests/test_luxcore_models.py against a rule with
# twice the nodes per piece, at grazing μ, through total internal reflection from below, over u in [U_MIN, 1]
ROUGHGLASS_ERROR_BOUND = 2e-5
# below this u the lobes are too narrow for the rule's nodes, and near η = 1 the transmitted lobe narrows to the
# straight-through delta (the bound is not certified there): refused
ROUGHGLASS_U_MIN = 0.1
ROUGHGLASS_ETA_MIN = 1.2
# "luxcore": the MIS mixture as read; "evaluate": ∫ Evaluate dω_i (Walter's BTDF with the η² radiance factor, a
# consistent pdf); "no_eta2": ∫ Evaluate dω_i with the transmitted part's η² factor dropped; "mixture_eta2": the
# MIS mixture with Sample's transmitted weight given Evaluate's η² factor (only the cos θ_h mismatch left)
ROUGHGLASS_CANDIDATES = ("luxcore", "evaluate", "no_eta2", "mixture_eta2")


def cauchy_fresnel(eta: float, cosi):
    """FresnelTexture::CauchyEvaluate(η, cos θ) as read: the side from the sign of cos θ (> 0: from the exterior),
    sin²θ_t by Snell, 1 at total internal reflection, else FrDiel2 (the exact unpolarized dielectric Fresnel)."""
    cosi = np.asarray(cosi, np.float64)
    entering = cosi > 0
    st2 = np.where(entering, 1.0 / eta ** 2, eta ** 2) * np.maximum(0.0, 1.0 - cosi * cosi)
    ct = np.sqrt(np.maximum(0.0, 1.0 - st2))
    ci = np.abs(cosi)
    e = np.where(entering, eta, 1.0 / eta)
    with np.errstate(invalid="ignore", divide="ignore"):
        f = (((ct - e * ci) / (ct + e * ci)) ** 2 + ((ci - e * ct) / (ci + e * ct)) ** 2) / 2.0
    return np.where(st2 >= 1.0, 1.0, f)


def schlick_D(r: float, c):
    """SchlickDistribution_D, isotropic: r/(π (c² r + 1 − c²)²), c = |cos θ_h|."""
    c2 = np.asarray(c, np.float64) ** 2
    d = c2 * r + 1.0 - c2
    return r / d / d / np.pi


def roughglass_evaluate(u: float, eta: float, L, E):
    """RoughGlassMaterial::Evaluate (through BSDF::Evaluate's grazing cut) for the camera path: light directions L
    (..., 3) and the eye direction E (3,), local (normal +z, the exterior, index 1, on its side; the interior
    index η). Returns (f |cos θ_L|, directPdfW, transmitted?) as read: no check that the half vector is a
    physical one (|·| on both of its cosines)."""
    r = u * u
    Lz, Ez = L[..., 2], E[2]
    trans = Lz * Ez < 0
    e = np.where(Lz > 0, 1.0 / eta, eta)                 # n_L/n_E
    wt = e[..., None] * L + E
    wt = np.where(wt[..., 2:3] < 0, -wt, wt)
    lsq = np.sum(wt * wt, -1)
    wt = wt / np.sqrt(lsq)[..., None]
    c_eh, c_lh = np.abs(wt @ E), np.sum(L * wt, -1)
    G = schlick_G1(r, Lz) * schlick_G1(r, Ez)
    dt = schlick_D(r, wt[..., 2])
    ft = np.abs(c_lh) * c_eh * dt * G / (abs(Ez) * lsq) * (1.0 - cauchy_fresnel(eta, c_lh))
    pt = 0.5 * dt * np.abs(c_lh) * e * e / lsq
    wr = L + E
    nr = np.linalg.norm(wr, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        wr = wr / nr[..., None]
        wr = np.where(wr[..., 2:3] < 0, -wr, wr)
        dr = schlick_D(r, wr[..., 2])
        fr = dr * G / (4.0 * abs(Ez)) * cauchy_fresnel(eta, wr @ E)
        pr = 0.5 * dr / (4.0 * np.abs(np.sum(L * wr, -1)))
    ok = (np.abs(Lz) >= COS_EPSILON) & (abs(Ez) >= COS_EPSILON) & (trans | (nr > 0))
    return (np.where(ok, np.where(trans, ft, fr), 0.0), np.where(ok, np.where(trans, pt, pr), 0.0), trans)


def roughglass_sample(u: float, eta: float, E, h):
    """RoughGlassMaterial::Sample for the camera path at the drawn microfacet normals h (..., 3), h_z > 0 (drawn
    with density D cos θ_h): (D, transmitted weight, its pdfW, reflected weight, its pdfW), each lobe's weight
    already divided by its pick probability ½ and zero where Sample rejects (total internal reflection; a
    reflection below the horizon or within the grazing cut)."""
    r = u * u
    d = schlick_D(r, h[..., 2])
    c_oh, Ez = h @ E, E[2]
    e = 1.0 / eta if Ez > 0 else eta                        # n_E/n_L
    st2 = e * e * np.maximum(0.0, 1.0 - c_oh * c_oh)
    c_ih = np.sqrt(np.maximum(0.0, 1.0 - st2)) * (-1.0 if Ez > 0 else 1.0)
    length = e * c_oh + c_ih
    Lt = length[..., None] * h - e * E
    Lr = 2.0 * c_oh[..., None] * h - E
    g_e = schlick_G1(r, Ez)
    with np.errstate(invalid="ignore", divide="ignore"):
        pt = 0.5 * d * np.abs(c_ih) / length ** 2
        wt = g_e * schlick_G1(r, Lt[..., 2]) * np.abs(c_oh) / (0.5 * abs(Ez)) * (1.0 - cauchy_fresnel(eta, c_ih))
        pr = 0.5 * d / (4.0 * np.abs(c_oh))
        wr = g_e * schlick_G1(r, Lr[..., 2]) * np.abs(c_oh) * cauchy_fresnel(eta, c_oh) / (0.5 * abs(Ez))
    okt = (st2 < 1.0) & (pt > 0)
    okr = (pr > 0) & (np.abs(Lr[..., 2]) >= COS_EPSILON) & (Lr[..., 2] * Ez > 0)
    return d, np.where(okt, wt, 0.0), np.where(okt, pt, 0.0), np.where(okr, wr, 0.0), np.where(okr, pr, 0.0)


def _pieces(cuts, n):
    """Gauss–Legendre with n nodes on each interval between consecutive cuts (the last axis)."""
    x, w = np.polynomial.legendre.leggauss(n)
    a, b = cuts[..., :-1, None], cuts[..., 1:, None]
    X, W = (a + b) / 2 + (b - a) / 2 * x, (b - a) / 2 * w
    return X.reshape(*X.shape[:-2], -1), W.reshape(*W.shape[:-2], -1)


def _touches(E, zcut, m=4001):
    """The t where a cut z = zcut(t) touches the ψ = 0 or ψ = π edge of the (t, ψ) rectangle (where a ψ piece
    appears or vanishes: a square-root kink in t), by sign changes on a grid refined by bisection."""
    ex, ez = E[0], E[2]

    def gap(t):
        s = np.sqrt(np.maximum(0.0, 1.0 - t * t))[:, None]
        z = zcut(t)
        return np.concatenate([t[:, None] * ez + s * ex - z, t[:, None] * ez - s * ex - z], 1)

    t = np.linspace(-1.0, 1.0, m)
    g = gap(t)
    out = []
    for j in range(g.shape[1]):
        i = np.nonzero(np.sign(g[:-1, j]) * np.sign(g[1:, j]) < 0)[0]
        a, b = t[i], t[i + 1]
        for _ in range(60):
            c = (a + b) / 2
            left = np.sign(gap(c)[:, j]) == np.sign(gap(a)[:, j])
            a, b = np.where(left, c, a), np.where(left, b, c)
        out += list((a + b) / 2)
    return out


def _rule_around(E, t_cuts, zcut, n):
    """A product rule over the unit sphere in coordinates about E: t = ω·E in [−1, 1] cut at t_cuts (where the
    integrand has a kink or jump in ω·E) and at the touching points of the cuts in z, and for each t node the
    azimuth ψ in [0, π] about E cut where ω_z = zcut(t) (jumps and kinks in ω_z: the horizon, the grazing cut, the
    half vector's flip); the integrands are even in ψ (E lies in the xz plane), so ψ in [π, 2π] is the factor 2.
    Returns the directions (..., 3) and weights (dω)."""
    ex, ez = E[0], E[2]
    tc = np.unique(np.clip(list(t_cuts) + _touches(E, zcut) + [-1.0, 1.0], -1.0, 1.0))
    t, wt = _pieces(tc, n)
    s = np.sqrt(1.0 - t * t)
    with np.errstate(invalid="ignore", divide="ignore"):
        v = (zcut(t) - t[:, None] * ez) / (s[:, None] * ex)
    # a cut outside the t node's range of ω_z (or ex = 0: ω_z does not depend on ψ) gives an empty piece
    psi = np.arccos(np.clip(np.nan_to_num(v, nan=2.0, posinf=2.0, neginf=-2.0), -1.0, 1.0))
    psi = np.sort(np.concatenate([np.zeros((len(t), 1)), psi, np.full((len(t), 1), np.pi)], 1), 1)
    P, WP = _pieces(psi, n)
    e1, e2 = np.array([-ez, 0.0, ex]), np.array([0.0, 1.0, 0.0])
    w = t[:, None, None] * E + s[:, None, None] * (np.cos(P)[..., None] * e1 + np.sin(P)[..., None] * e2)
    return w, 2.0 * wt[:, None] * WP


def _tir_cuts(eta):
    """The ω·E where Evaluate's transmitted Fresnel argument L·h reaches the critical angle from inside: with
    h ∝ e L + E, (L·h)² = (e + t)²/(e² + 1 + 2et) = 1 − 1/η², a quadratic in t, for e = η and 1/η; where
    |E·h| or |L·h| change sign (t = −1/e, −e); and the reflected half vector's critical angle, t = 1 − 2/η²."""
    k = 1.0 - 1.0 / eta ** 2
    out = [1.0 - 2.0 / eta ** 2]
    for e in (eta, 1.0 / eta):
        out += [-1.0 / e, -e]
        b = e * (1.0 - k)
        disc = b * b - e * e + k * (e * e + 1.0)
        if disc >= 0:
            out += [-b + np.sqrt(disc), -b - np.sqrt(disc)]
    return out


def roughglass_light_term(u: float, eta: float, E, n: int = 48, mis: bool = True, drop_eta2: bool = False):
    """The light-sampling expectation ∫ f cos θ_L w_L dω_L over the sphere (w_L the power heuristic with p_L =
    1/(4π) against Evaluate's directPdfW; mis=False: w_L = 1; drop_eta2: the transmitted f times (n_L/n_E)²)."""
    ez = E[2]
    zc = np.array([0.0, COS_EPSILON, -COS_EPSILON, -ez / eta if ez > 0 else -ez * eta])
    L, W = _rule_around(E, _tir_cuts(eta), lambda t: np.broadcast_to(zc, (len(t), len(zc))), n)
    f, p, trans = roughglass_evaluate(u, eta, L, E)
    if drop_eta2:
        f = f * np.where(trans, np.where(L[..., 2] > 0, 1.0 / eta, eta) ** 2, 1.0)
    g = f * (ENV_PDF ** 2 / (ENV_PDF ** 2 + p * p) if mis else 1.0)
    return float(np.sum(g * W))


def roughglass_bsdf_term(u: float, eta: float, E, n: int = 48, mis: bool = True, eta2: bool = False):
    """The BSDF-sampling expectation: Sample's weight times w_B (the power heuristic with its pdfW against p_L) over
    its true density D cos θ_h of h on the upper hemisphere (mis=False: w_B = 1; eta2: the transmitted weight
    given Evaluate's (n_E/n_L)²). Cuts: E·h = 0 and ± the critical cosine (total internal reflection from
    inside); in h_z the horizon, the reflected and the transmitted ray's horizons."""
    ex, ez = E[0], E[2]
    e = 1.0 / eta if ez > 0 else eta
    k = np.sqrt(1.0 - 1.0 / eta ** 2)

    def zcut(t):
        st2 = e * e * np.maximum(0.0, 1.0 - t * t)
        ln = e * t + (-1.0 if ez > 0 else 1.0) * np.sqrt(np.maximum(0.0, 1.0 - st2))
        with np.errstate(invalid="ignore", divide="ignore"):
            zr = np.where(t != 0, ez / (2.0 * np.where(t != 0, t, 1.0)), 2.0)
            zt = np.where((st2 < 1.0) & (ln != 0), e * ez / np.where(ln != 0, ln, 1.0), 2.0)
        return np.stack([np.zeros_like(t), zr, zt], 1)

    h, W = _rule_around(E, [0.0, k, -k, ex, -ex], zcut, n)
    up = h[..., 2] > 0
    h = np.where(up[..., None], h, np.array([0.0, 0.0, 1.0]))
    d, wt, pt, wr, pr = roughglass_sample(u, eta, E, h)
    if eta2:
        wt = wt * e * e
    if mis:
        wt, wr = wt * pt ** 2 / (ENV_PDF ** 2 + pt ** 2), wr * pr ** 2 / (ENV_PDF ** 2 + pr ** 2)
    g = 0.5 * (wt + wr) * d * h[..., 2]
    return float(np.sum(np.where(up, g, 0.0) * W))


def roughglass_albedo(u: float, eta: float, mu: float, candidate: str = "luxcore", n: int = 48) -> float:
    """a(μ) of roughglass (kr = kt = 1, exterior index 1, interior η, uroughness = vroughness = u) at a probe from
    the exterior side (μ > 0) or the interior side (μ < 0) of a plane in a white furnace under LuxCore's path
    tracer (ROUGHGLASS_CANDIDATES)."""
    if candidate not in ROUGHGLASS_CANDIDATES:
        raise ValueError(f"candidate {candidate!r} is not one of {ROUGHGLASS_CANDIDATES}")
    u = min(max(float(u), 1e-9), 1.0)
    mu = float(mu)
    E = np.array([np.sqrt(max(0.0, 1.0 - mu * mu)), 0.0, mu])
    if candidate == "evaluate":
        return roughglass_light_term(u, eta, E, n, mis=False)
    if candidate == "no_eta2":
        return roughglass_light_term(u, eta, E, n, mis=False, drop_eta2=True)
    return roughglass_light_term(u, eta, E, n) + roughglass_bsdf_term(u, eta, E, n,
                                                                       eta2=candidate == "mixture_eta2")


@functools.lru_cache(maxsize=4096)
def _roughglass(u, eta, mu, candidate):
    return roughglass_albedo(u, eta, mu, candidate)
