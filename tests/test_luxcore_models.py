"""LuxCore's own materials (fredholm/adapters/luxcore_models.py): the translation of ours and the albedos of
LuxCore's definitions without LuxCore (always), and renders that decide between readings where pyluxcore is
installed (skipped with one line otherwise)."""

import numpy as np
import pytest

import analytic_cases
from brdfs import microfacet as mf
from fredholm import adapters
from fredholm.adapters import luxcore
from fredholm.adapters import luxcore_models as lm
from fredholm.adapters import scene_export as se
from fredholm.adapters.base import NotTranslatable
from fredholm.gate import Check, judge

GLASS = {"bsdf": "dielectric", "albedo": 1.0, "eta": 1.5, "probes": 8}
ROUGHMATTE = {"bsdf": "oren_nayar", "albedo": 0.8, "roughness": 1.0, "probes": 8}
METAL2 = {"bsdf": "conductor", "albedo": 1.0, "alpha": 0.3, "eta": 0.2, "k": 3.0, "probes": 8}


def _props(text):
    out = {}
    for line in text.splitlines():
        if "=" in line:
            k, _, v = line.partition("=")
            out[k.strip()] = v.strip().strip('"')
    return out


def _material(p):
    return _props(adapters.get("luxcore").translate("bsdf_furnace", p)["scene"])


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


@pytest.mark.parametrize("p,why", [({"bsdf": "conductor"}, "no tint"),
                                   ({**METAL2, "distribution": 1}, "Beckmann"),
                                   ({"bsdf": "rough_dielectric", "geometry": "disk", "albedo": 1.0},
                                    "roughglass"),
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
