"""LuxCore's own materials (fredholm/adapters/luxcore_models.py): the translation of ours and the albedos of
LuxCore's definitions without LuxCore (always), and renders that decide between readings where pyluxcore is
installed (skipped with one line otherwise)."""

import numpy as np
import pytest

import analytic_cases
from analytic_cases import bsdf_furnace
from brdfs import microfacet as mf
from fredholm import adapters
from fredholm.adapters import luxcore
from fredholm.adapters import luxcore_models as lm
from fredholm.adapters import scene_export as se
from fredholm.adapters.base import NotTranslatable
from fredholm.gate import Check, judge
from test_luxcore import props

GLASS = {"bsdf": "dielectric", "albedo": 1.0, "eta": 1.5, "probes": 8}
ROUGHMATTE = {"bsdf": "oren_nayar", "albedo": 0.8, "roughness": 1.0, "probes": 8}
METAL2 = {"bsdf": "conductor", "albedo": 1.0, "alpha": 0.3, "eta": 0.2, "k": 3.0, "probes": 8}
ROUGHGLASS = {"bsdf": "rough_dielectric", "geometry": "disk", "albedo": 1.0, "alpha": 0.3, "eta": 1.5, "probes": 4}


def _material(p):
    return props(adapters.get("luxcore").translate("bsdf_furnace", p)["scene"])


def test_materials_are_translated_to_luxcores_own():
    s = _material(GLASS)
    assert (s["scene.materials.m000.type"], s["scene.materials.m000.interiorior"], s["scene.materials.m000.kr"],
            s["scene.materials.m000.kt"]) == ("glass", "1.5", "1.0 1.0 1.0", "1.0 1.0 1.0")
    assert "scene.materials.m000.cauchyb" not in s and "scene.materials.m000.filmthickness" not in s
    assert s["scene.lights.env.visibilitymapcache.enable"] == "0"
    s = _material(ROUGHMATTE)
    assert (s["scene.materials.m000.type"], s["scene.materials.m000.kd"], s["scene.materials.m000.sigma"]) == \
        ("roughmatte", "0.8 0.8 0.8", "1.0")
    s = _material(METAL2)
    assert (s["scene.materials.m000.type"], s["scene.materials.m000.n"], s["scene.materials.m000.k"]) == \
        ("metal2", "0.2 0.2 0.2", "3.0 3.0 3.0")
    assert s["scene.materials.m000.uroughness"] == s["scene.materials.m000.vroughness"] == "0.3"
    s = _material({**ROUGHGLASS, "albedo": 0.9})
    assert (s["scene.materials.m000.type"], s["scene.materials.m000.interiorior"],
            s["scene.materials.m000.exteriorior"], s["scene.materials.m000.kr"], s["scene.materials.m000.kt"]) == \
        ("roughglass", "1.5", "1.0", "0.9 0.9 0.9", "0.9 0.9 0.9")
    assert s["scene.materials.m000.uroughness"] == s["scene.materials.m000.vroughness"] == "0.3"
    assert "scene.materials.m000.filmthickness" not in s
    # the disk is one single-sided mesh (normal +z: LuxCore's exterior, index 1, above; the interior η below)
    job = adapters.get("luxcore").translate("bsdf_furnace", ROUGHGLASS)
    ((v, f),) = job["meshes"].values()
    assert np.all(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])[:, 2] > 0)


@pytest.mark.parametrize("p,why", [({"bsdf": "conductor"}, "no tint"),
                                   ({**METAL2, "distribution": 1}, "Beckmann"),
                                   ({**ROUGHGLASS, "alpha": 0.05}, "certified for alpha"),
                                   ({**ROUGHGLASS, "eta": 1.1}, "certified for eta"),
                                   ({"bsdf": "phong"}, "no LuxCore material")])
def test_what_is_not_derived_is_refused_with_its_reason(p, why):
    with pytest.raises(NotTranslatable, match=why):
        adapters.get("luxcore").translate("bsdf_furnace", p)


def test_roughmatte_closed_form_against_quadrature_of_the_definition():
    """The closed form of roughmatte's a(μ) against a float64 quadrature of LuxCore's f cos θ_i as read, where
    the integrand is hardest (grazing μ, where max(cos θ_i, cos θ_o) switches at θ_i ≈ 90°, and σ large): to
    1e-8; a(1) = kd A and σ = 0 is Lambert."""
    for sigma in (0.0, 0.3, 1.0, 3.0):
        for mu in (1e-3, 0.02, 0.3, 0.7, 1.0):
            a = float(lm.roughmatte_albedo(1.0, sigma, mu))
            assert abs(a - lm.roughmatte_albedo_quadrature(sigma, mu)) < 1e-8, (sigma, mu)
    assert lm.roughmatte_albedo(1.0, 1.0, 1.0) == pytest.approx(lm.oren_nayar_AB(1.0)[0], abs=1e-15)
    assert np.allclose(lm.roughmatte_albedo((0.2, 0.5, 0.8), 0.0, 0.4), (0.2, 0.5, 0.8), atol=1e-15)


def test_metal2_quadrature_error_at_its_hardest():
    """The metal2 quadrature at its default nodes against one with twice the nodes in θ and φ, at grazing μ and
    over u from 0.01 to 1, both readings: below ERROR_BOUND."""
    worst = 0.0
    for cand in lm.METAL2_CANDIDATES:
        for u in (0.01, 0.1, 0.3, 1.0):
            for mu in (1e-3, 0.02, 0.5, 1.0):
                a = lm.metal2_albedo(u, 0.2, 3.0, mu, cand)
                b = lm.metal2_albedo(u, 0.2, 3.0, mu, cand, n_t=128, n_phi=64)
                worst = max(worst, abs(a - b))
    assert worst < lm.ERROR_BOUND, worst


def test_metal2_fresnel_as_read_and_how_far_it_is_from_the_exact_one():
    """GeneralEvaluate is the exact Fresnel at k = 0 (the dielectric's, n > 1 and n < 1) and an approximation of
    the conductor's for k > 0: at n = 0.2, k = 3 it reads 0.99 at cos θ = 0.3 where the exact is 0.92."""
    c = np.linspace(0.01, 1.0, 50)
    for n in (1.5, 0.7):
        assert np.abs(lm.general_fresnel(n, 0.0, c) - mf.fresnel_conductor(c, n, 0.0)).max() < 1e-12
    assert lm.general_fresnel(0.2, 3.0, 1.0) == pytest.approx(mf.fresnel_conductor(1.0, 0.2, 3.0), abs=1e-12)
    assert lm.general_fresnel(0.2, 3.0, 0.3) - mf.fresnel_conductor(0.3, 0.2, 3.0) > 0.06


def test_expected_values_follow_luxcores_definitions():
    """Glass: every probe L_env (lossless closed mesh); roughmatte: its own closed form, not the case's Fujii
    form (which the same σ = 1 puts 14–19 % higher); metal2: above L_env at grazing (Schlick's separable G
    barely masks there), and 1–3 % off fredholm's GGX conductor on the case's probes."""
    ad = adapters.get("luxcore")
    assert np.array_equal(ad.expected("bsdf_furnace", GLASS), np.ones((1, 10, 3)))
    own = analytic_cases.get("bsdf_furnace").expected(**ROUGHMATTE)[0, 1:8, 0]
    e = ad.expected("bsdf_furnace", ROUGHMATTE)[0, 1:8, 0]
    assert np.all(e / own < 0.9), e / own
    assert e[-1] == pytest.approx(0.8 * lm.oren_nayar_AB(1.0)[0], rel=0.01)   # μ = 1: on an edge, faces at μ < 1
    assert lm.metal2_albedo(0.1, 0.2, 3.0, 0.02) > 1.5
    m = ad.expected("bsdf_furnace", METAL2)[0, 1:8, 0]
    assert np.abs(m / analytic_cases.get("bsdf_furnace").expected(**METAL2)[0, 1:8, 0] - 1).max() > 0.02
    assert "metal2" in ad.model_definition("bsdf_furnace", METAL2)


def _grazing_and_critical(eta):
    """The hardest probes of roughglass's quadrature: grazing from both sides and total internal reflection's
    critical angle from below (where Fresnel has its square-root kink)."""
    return (1e-3, -1e-3, 0.02, -0.02, -np.sqrt(1.0 - 1.0 / eta ** 2))


def test_roughglass_quadrature_error_where_hardest():
    """The roughglass reading at the default rule against a rule with twice the nodes per piece, at u = U_MIN,
    η = 1.5: grazing from both sides and at the critical angle from below, below ROUGHGLASS_ERROR_BOUND."""
    u, eta = lm.ROUGHGLASS_U_MIN, 1.5
    worst = max(abs(lm.roughglass_albedo(u, eta, mu) - lm.roughglass_albedo(u, eta, mu, n=96))
                for mu in _grazing_and_critical(eta)[1:4])
    assert worst < lm.ROUGHGLASS_ERROR_BOUND, worst


@pytest.mark.slow
def test_roughglass_quadrature_error_over_its_range():
    """As above over u in {U_MIN, 0.3, 1} and η in {ETA_MIN, 1.5, 3}, at the hardest probes and μ = ±0.5, ±1."""
    worst = 0.0
    for eta in (lm.ROUGHGLASS_ETA_MIN, 1.5, 3.0):
        for u in (lm.ROUGHGLASS_U_MIN, 0.3, 1.0):
            for mu in _grazing_and_critical(eta) + (0.5, -0.5, 1.0, -1.0):
                worst = max(worst, abs(lm.roughglass_albedo(u, eta, mu) - lm.roughglass_albedo(u, eta, mu, n=96)))
    assert worst < lm.ROUGHGLASS_ERROR_BOUND, worst


def _simulated_probe(u, eta, mu, n, rng):
    """LuxCore's one-bounce furnace estimator as read, simulated in float64 with the same Evaluate and Sample: a
    direct-light sample (uniform sphere, pdf 1/(4π), power-heuristic weight against directPdfW) plus a BSDF
    sample (h from SchlickDistribution_SampleH's u₀, u₁, the lobe by a third number, weight against its
    pdfW). Its mean and standard error."""
    E = np.array([np.sqrt(1.0 - mu * mu), 0.0, mu])
    z = rng.uniform(-1.0, 1.0, n)
    ph = rng.uniform(0.0, 2 * np.pi, n)
    L = np.stack([np.sqrt(1 - z * z) * np.cos(ph), np.sqrt(1 - z * z) * np.sin(ph), z], -1)
    f, p, _ = lm.roughglass_evaluate(u, eta, L, E)
    light = f * lm.ENV_PDF / (lm.ENV_PDF ** 2 + p * p)
    u0, u1, lobe = rng.uniform(size=(3, n))
    r = u * u
    c2 = u0 / (r * (1 - u0) + u0)
    h = np.stack([np.sqrt(1 - c2) * np.cos(2 * np.pi * u1), np.sqrt(1 - c2) * np.sin(2 * np.pi * u1), np.sqrt(c2)],
                 -1)
    _, wt, pt, wr, pr = lm.roughglass_sample(u, eta, E, h)
    w, q = np.where(lobe < 0.5, wt, wr), np.where(lobe < 0.5, pt, pr)
    x = light + w * q * q / (lm.ENV_PDF ** 2 + q * q)
    return x.mean(), x.std() / np.sqrt(n)


def test_roughglass_quadrature_against_the_simulated_estimator():
    """The quadrature's reading against a float64 simulation of the estimator it integrates (the rule's cuts,
    its density change from (u₀, u₁) to h, its lobe weights): within 4 standard errors at grazing from above,
    at the critical angle from below and at normal incidence from below, 10⁶ samples each; a(μ) with the
    η² factor dropped (a planted error) is outside by far."""
    rng = np.random.default_rng(11)
    for mu in (0.02, -np.sqrt(1 - 1 / 1.5 ** 2), -1.0):
        m, se_ = _simulated_probe(0.3, 1.5, mu, 10 ** 6, rng)
        assert abs(lm.roughglass_albedo(0.3, 1.5, mu) - m) < 4 * se_, (mu, m, se_)
        assert abs(lm.roughglass_albedo(0.3, 1.5, mu, "no_eta2") - m) > 20 * se_, mu


def test_roughglass_expected_values():
    """The disk's probes read roughglass's own a(±μ) (above 1 at grazing from both sides, where Schlick's
    separable G barely masks), far from fredholm's rough_dielectric (Smith G₂, consistent sampling) at the same
    α, η and from the other readings; a tint on both lobes scales a linearly."""
    ad = adapters.get("luxcore")
    e = ad.expected("bsdf_furnace", ROUGHGLASS)[0, :, 0]
    mus = bsdf_furnace.mus(bsdf_furnace.params(**ROUGHGLASS))
    assert np.allclose(e, [lm.roughglass_albedo(0.3, 1.5, s * m) for s in (1, -1) for m in mus], atol=1e-12)
    assert e[0] > 1.5 and e[4] > 1.5
    ours = analytic_cases.get("bsdf_furnace").expected(**ROUGHGLASS)[0, :, 0]
    assert np.abs(e / ours - 1).max() > 0.5
    for cand in lm.ROUGHGLASS_CANDIDATES[1:]:
        assert max(abs(lm.roughglass_albedo(0.3, 1.5, mu, cand) / lm.roughglass_albedo(0.3, 1.5, mu) - 1)
                   for mu in (0.3, -0.3, 1.0, -1.0)) > 0.05, cand
    tinted = ad.expected("bsdf_furnace", {**ROUGHGLASS, "albedo": 0.5})[0, :, 0]
    assert np.allclose(tinted, 0.5 * e, rtol=1e-12)
    assert "roughglass" in ad.model_definition("bsdf_furnace", ROUGHGLASS)


needs_luxcore = pytest.mark.skipif(luxcore.luxcore_version() is None, reason="pyluxcore not installed "
                                   "(pip install -e '.[luxcore]')")


def _render(p, spp, seed):
    from fredholm import replicas

    ad = adapters.get("luxcore")
    r = replicas.render(ad, adapters.Request("bsdf_furnace", p, spp=spp, seed=seed), ad.replicas)
    ex = se.export(analytic_cases.get("bsdf_furnace").scene(**p), motion=True)
    chk = Check("t", "bsdf_furnace", p, "f32", spp)

    def verdict(alb):
        e = se.probe_expected("bsdf_furnace", ex, lambda name, mu: alb(ex.materials[name], mu), "LuxCore",
                              ups=luxcore.probe_ups(ex))
        return judge(chk, r.moments, 1e-3, 1.0, dof=r.dof, expected=e).verdict

    return verdict


@needs_luxcore
def test_render_glass_sphere_is_invisible():
    """A glass sphere (η = 1.5, kr = kt = 1) in the furnace, unbounded depth (1024): no bias detected against
    L_env; the same render judged against a 2 % loss (a = 0.98) is biased."""
    verdict = _render(GLASS, 256, 3)
    assert verdict(luxcore.albedo) == "no bias detected"
    assert verdict(lambda m, mu: 0.98 * luxcore.albedo(m, mu)) == "biased"


@needs_luxcore
def test_render_roughmatte_is_the_original_oren_nayar():
    """roughmatte at σ = 1: no bias detected against its own albedo (σ in radians); against σ read in degrees
    (A ≈ 1, B ≈ 0: Lambert) or against fredholm's Fujii form at the same σ, the same render is biased."""
    from brdfs import oren_nayar

    verdict = _render(ROUGHMATTE, 256, 5)
    assert verdict(luxcore.albedo) == "no bias detected"
    degrees = lambda m, mu: lm.roughmatte_albedo(0.8, np.radians(1.0), mu) * np.ones(3)   # noqa: E731
    assert verdict(degrees) == "biased"
    fujii = lambda m, mu: np.full(3, float(np.ravel(oren_nayar.albedo(0.8, [1.0], mu))[0]))   # noqa: E731
    assert verdict(fujii) == "biased"


@needs_luxcore
def test_render_metal2_decides_its_sampling_reading():
    """metal2 (u = 0.3, n = 0.2, k = 3): the render fits the reading in which Schlick sampling's pdf D (for a
    density D cos θ_h) enters the MIS mixture ("luxcore"), and is biased against ∫ f cos θ_i ("evaluate", a
    consistent pdf), against the exact conductor Fresnel in place of GeneralEvaluate, against u squared, and
    against fredholm's own GGX conductor (height-correlated Smith G₂, exact Fresnel) at the same α, n, k."""
    from brdfs import conductor

    verdict = _render(METAL2, 256, 7)
    assert verdict(luxcore.albedo) == "no bias detected"
    assert verdict(lambda m, mu: luxcore.albedo(m, mu, "evaluate")) == "biased"
    exact = lambda m, mu: np.full(3, lm.metal2_albedo(0.3, 0.2, 3.0, mu,   # noqa: E731
                                                      fresnel=lambda n, k, c: mf.fresnel_conductor(c, n, k)))
    assert verdict(exact) == "biased"
    assert verdict(lambda m, mu: np.full(3, lm.metal2_albedo(0.09, 0.2, 3.0, mu))) == "biased"
    ours = lambda m, mu: np.full(3, float(np.ravel(conductor.albedo(1.0, (0.3, 0.0, 0.2, 3.0), mu))[0]))  # noqa
    assert verdict(ours) == "biased"


@pytest.mark.slow
@needs_luxcore
def test_render_roughglass_decides_its_reading():
    """roughglass on the disk (u = 0.3, η = 1.5; 8 probes, 4 from each side, 16 replicas × 64 spp): no bias
    detected against the MIS mixture as read (Evaluate with Walter's η² radiance factor, Sample without it,
    Schlick's pdf D for the density D cos θ_h); biased against ∫ Evaluate dω ("evaluate"), against it with the
    η² factor dropped ("no_eta2"), against the mixture with Sample given the η² factor ("mixture_eta2"), and
    against fredholm's own rough_dielectric at the same α, η."""
    from brdfs import rough_dielectric

    verdict = _render(ROUGHGLASS, 64, 1)
    assert verdict(luxcore.albedo) == "no bias detected"
    for cand in lm.ROUGHGLASS_CANDIDATES[1:]:
        assert verdict(lambda m, mu, c=cand: luxcore.albedo(m, mu, roughglass_candidate=c)) == "biased", cand
    ours = lambda m, mu: np.full(3, float(np.ravel(rough_dielectric.albedo(1.0, (0.3, 1.5), mu))[0]))  # noqa
    assert verdict(ours) == "biased"
