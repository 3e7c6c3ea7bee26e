"""Blender's own model definitions that the Cycles adapter judges against (fredholm/adapters/cycles_models.py), and
the translation of each BSDF row to its node, without Blender (always run): each closed form or quadrature
checked against Blender's definition written out here independently (Metallic GGX/Beckmann, the singular
Metallic, Oren–Nayar, Multiscatter GGX, Glossy, Fresnel-mixed and rough Glass, the Refraction BSDF)."""

import numpy as np
import pytest

from fredholm import adapters
from fredholm.adapters import cycles as cy
from fredholm.adapters import NotTranslatable

from cycles_common import _fresnel_dielectric, job   # tests/ is on sys.path


def _blender_ggx_albedo(alpha, n, k, mu, nodes=1200, F=None):
    """a(μ) of Cycles' GGX Metallic BSDF transcribed from Blender 5.0's source (closure/bsdf_microfacet.h:
    eval = F(ω_view·h) D/(4 cos θ_view) / (1 + Λ_view + Λ_light), bsdf_D, bsdf_lambda; closure/bsdf_util.h:
    fresnel_conductor_polarized's u, v form), integrated directly over light directions (a tensor Gauss–Legendre
    rule in cos θ and φ): a rule independent of brdfs/microfacet.py's quadrature over normals."""
    a2 = alpha * alpha
    lam = lambda c: 0.5 * (np.sqrt(1 + a2 * np.maximum(1 / (c * c) - 1, 0)) - 1)  # noqa: E731

    def fresnel(c):
        t1 = n * n - k * k - (1 - c * c)
        t2 = np.sqrt(t1 * t1 + (2 * n * k) ** 2)
        u, v2 = np.sqrt(np.maximum(0.5 * (t2 + t1), 0)), np.maximum(0.5 * (t2 - t1), 0)
        rs = ((c - u) ** 2 + v2) / ((c + u) ** 2 + v2)
        t3, t4 = (n * n - k * k) * c, 2 * n * k * c
        rp = ((t3 - u) ** 2 + (t4 - np.sqrt(v2)) ** 2) / ((t3 + u) ** 2 + (t4 + np.sqrt(v2)) ** 2)
        return (rs + rp) / 2

    view = np.array([np.sqrt(1 - mu * mu), 0.0, mu])
    x, w = np.polynomial.legendre.leggauss(nodes)
    C, P = np.meshgrid((x + 1) / 2, np.pi * (x + 1), indexing="ij")
    W = np.outer(w / 2, w * np.pi)
    s = np.sqrt(1 - C * C)
    light = np.stack([s * np.cos(P), s * np.sin(P), C], -1)
    h = light + view
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    D = a2 / (np.pi * (1 - h[..., 2] ** 2 + a2 * h[..., 2] ** 2) ** 2)
    fresnel = fresnel if F is None else F
    return float(np.sum(fresnel(h @ view) * D / (4 * mu) / (1 + lam(mu) + lam(C)) * W))


def test_metallic_ggx_is_blenders_definition_to_the_error_bound():
    """bsdf_furnace's default (the GGX conductor, α = 0.3, n = 1.5, k = 0, tint 0.8) becomes Cycles' Metallic BSDF:
    GGX, physical conductor, Roughness = √α in float32. cycles_models.albedo (fredholm's conductor quadrature
    at α = Roughness²) matches Blender's eval transcribed and integrated independently within ERROR_BOUND at the
    hardest μ of the facets sent (the most grazing one), and at a metal and at normal incidence."""
    from fredholm.adapters import cycles_models as cm

    p = {}
    (node,) = job("bsdf_furnace", **p)["materials"].values()
    assert (node["node"], node["distribution"], node["fresnel"]) == ("metallic", "GGX", "PHYSICAL_CONDUCTOR")
    assert node["roughness"] == float(np.float32(np.sqrt(0.3))) and node["weight"] == 0.8
    assert node["ior"] == [1.5] * 3 and node["extinction"] == [0.0] * 3 and node["thin_film"] == 0.0
    ex = adapters.get("cycles").export("bsdf_furnace", p)
    mus = [mu for v in cy.probe_views(ex) for _, _, mu in v.faces]
    hardest = min(mus)
    alpha = cm.metallic_alpha(node["roughness"])
    assert abs(alpha - 0.3) < 1e-7
    for mu, n, k in ((hardest, 1.5, 0.0), (hardest, 0.2, 3.0), (1.0, 1.5, 0.0)):
        got = cm.albedo(dict(node, ior=[n] * 3, extinction=[k] * 3, weight=1.0), mu)
        ref = _blender_ggx_albedo(alpha, n, k, mu)
        assert np.all(np.abs(got - ref) < cm.ERROR_BOUND), (mu, n, k, got, ref)
    # the planted mapping α = Roughness moves a(μ) by far more than any render's error
    wrong = cm.albedo(node, hardest, alpha_of=lambda r: r)
    assert np.all(np.abs(wrong / cm.albedo(node, hardest) - 1) > 0.1)


def _blender_beckmann_albedo(alpha, n, k, mu, nodes=400, F=None):
    """a(μ) of Cycles' Beckmann Metallic BSDF transcribed from Blender 5.0's source (closure/bsdf_microfacet.h:
    bsdf_D's Beckmann, bsdf_lambda_from_sqr_alpha_tan_n's rational Λ cut to 0 below α² tan²θ = 0.39, the same
    eval as GGX; the exact conductor Fresnel in complex form), integrated directly over light directions: tensor
    Gauss–Legendre in (cos θ, φ) with cos θ split at the cut, where G₂ has its kink (an independent rule, over
    light directions, not brdfs/microfacet.py's over normals)."""
    a2 = alpha * alpha

    def lam(c):
        s = a2 * np.maximum(1 / (c * c) - 1, 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            a = 1 / np.sqrt(s)
            v = ((0.396 * a - 1.259) * a + 1) / ((2.181 * a + 3.535) * a)
        return np.where(s < 0.39, 0.0, v)

    def fresnel(c):
        eta = n + 1j * k
        s = np.sqrt(eta * eta - (1 - c * c) + 0j)
        rs, rp = (c - s) / (c + s), (eta * eta * c - s) / (eta * eta * c + s)
        return (abs(rs) ** 2 + abs(rp) ** 2) / 2

    fresnel = fresnel if F is None else F
    view = np.array([np.sqrt(1 - mu * mu), 0.0, mu])
    x, w = np.polynomial.legendre.leggauss(nodes)
    cut = alpha / np.sqrt(a2 + 0.39)
    total = 0.0
    for c0, c1 in ((0.0, cut), (cut, 1.0)):
        for p0, p1 in ((0.0, np.pi / 2), (np.pi / 2, np.pi)):   # φ ∈ [0, π], doubled (even in φ)
            C, P = np.meshgrid(c0 + (c1 - c0) * (x + 1) / 2, p0 + (p1 - p0) * (x + 1) / 2, indexing="ij")
            W = 2 * np.outer(w * (c1 - c0) / 2, w * (p1 - p0) / 2)
            s = np.sqrt(1 - C * C)
            h = np.stack([s * np.cos(P), s * np.sin(P), C], -1) + view
            h /= np.linalg.norm(h, axis=-1, keepdims=True)
            z2 = h[..., 2] ** 2
            D = np.exp(-(1 - z2) / (z2 * a2)) / (np.pi * a2 * z2 * z2)
            total += np.sum(fresnel(h @ view) * D / (4 * mu) / (1 + lam(mu) + lam(C)) * W)
    return float(total)


def test_metallic_beckmann_is_blenders_definition_to_the_error_bound():
    """bsdf_furnace's conductor with distribution=1 becomes Cycles' Metallic BSDF, Beckmann, physical conductor,
    Roughness √α in float32. cycles_models.albedo (our conductor's quadrature over normals with Blender's Λ and
    the cut as a breakpoint) matches Blender's eval transcribed and integrated over light directions within
    ERROR_BOUND at the grazing facet sent (where Λ is largest), a metal, and normal incidence (measured 4e-13).
    The substitution leaves our own numbers alone (Λ passed as our exact Λ gives the same float, bit for bit);
    our exact-Λ Beckmann conductor differs by 0.2 % at the grazing facet, α = Roughness or GGX by far more."""
    from fredholm.adapters import cycles_models as cm
    from brdfs import conductor, microfacet as mf

    p = {"distribution": 1, "probes": 8}
    node = job("bsdf_furnace", **p)["materials"]["m"]
    assert node == dict(node, node="metallic", distribution="BECKMANN", fresnel="PHYSICAL_CONDUCTOR", weight=0.8,
                        ior=[1.5] * 3, extinction=[0.0] * 3, thin_film=0.0)
    assert node["roughness"] == float(np.float32(np.sqrt(0.3)))
    ex = adapters.get("cycles").export("bsdf_furnace", p)
    hardest = min(mu for v in cy.probe_views(ex) for _, _, mu in v.faces)
    alpha = cm.metallic_alpha(node["roughness"])
    for mu, n, k in ((hardest, 1.5, 0.0), (hardest, 0.2, 3.0), (1.0, 1.5, 0.0)):
        got = cm.albedo(dict(node, ior=[n] * 3, extinction=[k] * 3, weight=1.0), mu)
        ref = _blender_beckmann_albedo(alpha, n, k, mu)
        assert np.all(np.abs(got - ref) < cm.ERROR_BOUND), (mu, n, k, got, ref)
    F = lambda c: mf.fresnel_conductor(c, 1.5, 0.0)  # noqa: E731
    own = mf.single_scatter_albedo(mf.BECKMANN, alpha, hardest, F)
    assert mf.single_scatter_albedo(mf.BECKMANN, alpha, hardest, F, lam=lambda w: mf.lam(1, alpha, w)) == own
    assert own == float(np.ravel(conductor.albedo(1.0, (alpha, 1, 1.5, 0.0), hardest))[0])
    blender = cm.albedo(node, hardest)[0] / 0.8
    assert 1e-3 < blender / own - 1 < 4e-3   # measured 2.3e-3
    assert abs(cm.beckmann_sampled_albedo(alpha, 1.5, 0.0, hardest) / blender - 1) < 4e-3
    for wrong in (cm.albedo(node, hardest, alpha_of=lambda r: r), cm.albedo(dict(node, distribution="GGX"), hardest)):
        assert np.all(np.abs(wrong / cm.albedo(node, hardest) - 1) > 0.1)


def test_mirror_becomes_the_singular_metallic_bsdf():
    """Our mirror (tint 0.8, n = 1.5, k = 0) becomes Cycles' Metallic BSDF at Roughness 0, physical conductor:
    a singular closure weighted by the exact conductor Fresnel, so the expected value per facet is the mirror's
    own a(μ) = tint F(μ) (the case's closed form where the footprint lies on one facet); a coloured tint is
    refused."""
    from analytic_cases import bsdf_furnace

    p = {"bsdf": "mirror", "probes": 8}
    node = job("bsdf_furnace", **p)["materials"]["m"]
    assert node == dict(node, node="metallic", fresnel="PHYSICAL_CONDUCTOR", roughness=0.0, weight=0.8,
                        ior=[1.5] * 3, extinction=[0.0] * 3)
    ex = adapters.get("cycles").export("bsdf_furnace", p)
    views = cy.probe_views(ex)
    e = adapters.get("cycles").expected("bsdf_furnace", p)[0, :, 0]
    for j, v in enumerate(views):
        if len(v.faces) == 1 and abs(v.faces[0][1] - 1) < 1e-12:
            mu = v.faces[0][2]
            assert abs(e[j] - 0.8 * _fresnel_dielectric(mu, 1.5)) < 1e-12   # k = 0: the dielectric's F
    assert not np.allclose(e, bsdf_furnace.expected(**p)[0, :, 0], rtol=1e-3)   # the facets' μ, not the sphere's
    ex.materials["m"].albedo = (0.8, 0.7, 0.6)
    with pytest.raises(NotTranslatable, match="coloured mirror tint"):
        cy.material("m", ex.materials["m"])


def _blender_oren_nayar_albedo(color, sigma, mu, nodes=400):
    """a(μ) of Cycles' Oren–Nayar transcribed from Blender 5.0's source (closure/bsdf_oren_nayar.h:
    bsdf_oren_nayar_get_intensity and bsdf_oren_nayar_param; svm/closure.h: weight = Color), integrated directly
    over light directions: tensor Gauss–Legendre in (cos θ_l, φ) on the pieces where the integrand is smooth
    (cos θ_l split at μ, where t = max(μ_l, μ_v) switches; φ split at ±π/2, where s changes sign)."""
    a = 1 / (np.pi + sigma * (np.pi / 2 - 2 / 3))
    b = sigma * a

    def G(c):
        s = np.sqrt(1 - c * c)
        th = np.arccos(c)
        return s * (th - 2 / 3 - s * c) + 2 / 3 * (s / c) * (1 - s ** 3)

    Eavg = a * np.pi + (2 * np.pi - 5.6) / 3 * b
    Ems = color ** 2 * (Eavg / (1 - Eavg)) / (1 - color * (1 - Eavg)) / np.pi
    ms = Ems * (1 - (a * np.pi + b * G(mu)))
    x, w = np.polynomial.legendre.leggauss(nodes)
    total = 0.0
    for c0, c1 in ((0.0, mu), (mu, 1.0)):
        for p0, p1 in ((-np.pi / 2, np.pi / 2), (np.pi / 2, 3 * np.pi / 2)):
            C, P = np.meshgrid(c0 + (c1 - c0) * (x + 1) / 2, p0 + (p1 - p0) * (x + 1) / 2, indexing="ij")
            W = np.outer(w * (c1 - c0) / 2, w * (p1 - p0) / 2)
            s = np.sqrt(1 - C * C) * np.sqrt(1 - mu * mu) * np.cos(P)   # ω_l·ω_v − μ_l μ_v
            t = np.where(s > 0, s / np.maximum(C, mu), s)
            f_cos = C * (a + b * t + ms * (1 - (a * np.pi + b * G(C))))
            total += np.sum(color * f_cos * W)
    return float(total)


def test_oren_nayar_is_blenders_definition_in_closed_form():
    """bsdf_furnace with Oren–Nayar becomes Cycles' Diffuse BSDF with Roughness σ. cycles_models' closed form
    a(μ) = c [E(μ) + c² Ē (1 − E(μ))/(1 − c(1 − Ē))] matches Blender's eval transcribed and integrated directly
    (2-D quadrature) to 1e-9 at grazing, middle and normal μ; Blender's Ē = aπ + b(2π − 5.6)/3 is the exact
    cosine-weighted mean 2∫E(μ)μ dμ (a 1-D Gauss–Legendre rule in θ, smooth there, agrees to 1e-14). The
    planted definitions — fredholm's own Oren–Nayar (no multiple-scattering lobe) and the lobe with c² instead
    of c³ — are far from it."""
    from fredholm.adapters import cycles_models as cm
    from brdfs import oren_nayar

    p = {"bsdf": "oren_nayar", "roughness": 1.0}
    (node,) = job("bsdf_furnace", **p)["materials"].values()
    assert node == dict(node, node="diffuse", color=[0.8] * 3, roughness=1.0)
    for sigma in (0.3, 1.0):
        a, b = cm.oren_nayar_AB(sigma)
        x, w = np.polynomial.legendre.leggauss(64)
        th = np.pi / 4 * (x + 1)
        quad = 2 * np.sum(w * np.pi / 4 * (a * np.pi + b * oren_nayar.G(np.cos(th))) * np.cos(th) * np.sin(th))
        assert abs(quad - cm.oren_nayar_mean_albedo(sigma)) < 1e-14
        for mu in (0.02, 0.5, 1.0):
            for c in (0.8, 1.0):
                got = cm.albedo(dict(node, color=[c] * 3, roughness=sigma), mu)
                ref = _blender_oren_nayar_albedo(c, sigma, mu)
                assert np.all(np.abs(got - ref) < 1e-9), (sigma, mu, c, got, ref)
    assert np.allclose(cm.albedo(dict(node, color=[1.0] * 3), 0.3), 1.0, rtol=0, atol=1e-15)   # energy kept
    own = float(np.ravel(oren_nayar.albedo(0.8, [1.0], 1.0))[0])
    got = cm.albedo(node, 1.0)[0]
    assert got - own > 0.1 and got - float(cm.oren_nayar_albedo(0.8, 1.0, 1.0, power=2)) < -0.02
    # roughness 0 (below Blender's 1e-5) is Lambert
    assert job("bsdf_furnace", bsdf="oren_nayar", roughness=0.0)["materials"]["m"]["roughness"] == 0.0


def test_multiscatter_ggx_is_blenders_table_definition():
    """The compensated conductor at n = k = 0 becomes Cycles' Glossy BSDF, Multiscatter GGX, Color ρ, Roughness
    √α. Blender's table (cycles_precompute.cpp: ggx_E, ggx_Eavg) computed from its definition: nodes computed at
    clamp(i/31, 1e-4, 1) and read at i/31, the singular node 0 (α = 1e-8) exactly 1, Ē = 2∫E μ dμ, read with
    lookup_table_read's linear interpolation. With the table exact, Blender's multiplicative scaling
    ρE(1 + F_ms(1 − E)/E) is Kulla–Conty's additive albedo ρE + F_ms' (1 − E): fredholm's compensated conductor
    to its own table's bound; Blender's albedo differs from it by its table's interpolation only."""
    from brdfs import compensated_conductor as cc, microfacet as mf
    from fredholm.adapters import cycles_models as cm

    ad = adapters.get("cycles")
    node = ad.translate("bsdf_furnace", {"bsdf": "compensated_conductor", "eta": 0.0, "k": 0.0, "alpha": 0.3,
                                         "albedo": 0.6})["materials"]["m"]
    assert (node["node"], node["distribution"], node["color"]) == ("glossy", "MULTI_GGX", [0.6] * 3)
    assert node["roughness"] == float(np.float32(np.sqrt(0.3)))
    assert [cm.ggx_table_coordinate(i) for i in (0, 1, 31)] == [1e-4, 1 / 31, 1.0]
    assert cm.ggx_E_node(0, 5) == 1.0 and cm.ggx_Eavg_node(0) == 1.0
    assert cm.ggx_E_node(17, 9) == mf.single_scatter_albedo(mf.GGX, (17 / 31) ** 2, 9 / 31)
    # Ē by an independent rule (μ = u², 200 Gauss–Legendre nodes in u): the graded rule agrees to 1e-9
    u, w = np.polynomial.legendre.leggauss(200)
    u, w = (u + 1) / 2, w / 2
    eavg = sum(wi * 2 * ui * 2 * ui ** 2 * mf.single_scatter_albedo(mf.GGX, 1.0, ui ** 2) for ui, wi in zip(u, w))
    assert abs(cm.ggx_Eavg_node(31) - eavg) < 1e-9
    # the lookup: node values at the nodes, linear between, saturated outside
    assert cm.ggx_E_table(1.0, 1.0) == cm.ggx_E_node(31, 31) and abs(cm.ggx_E_table(17 / 31, 1.0) - cm.ggx_E_node(17, 31)) < 1e-7
    t = float(np.float32(0.3)) * 31 - 9
    mid = (1 - t) * cm.ggx_E_node(17, 9) + t * cm.ggx_E_node(17, 10)
    assert abs(cm.ggx_E_table(17 / 31, 0.3) - mid) < 1e-6 and cm.ggx_E_table(2.0, -1) == cm.ggx_E_node(31, 0)
    r, mus = node["roughness"], (0.02, 0.3, 0.7, 1.0)
    for rho in (1.0, 0.6):
        params = cc.pack(_cc_material(rho))
        for mu in mus:
            e = cm._conductor_albedo(r * r, 0.0, 0.0, mu)
            exact = float(cm.multi_ggx_albedo([rho], r, mu, table=lambda r_, m_: (e, 1 - cc.table(r * r)[1]))[0])
            ours = float(np.ravel(cc.albedo(rho, params, mu))[0])
            assert abs(exact - ours) <= cc.bound_at(r * r, mu)
    # Blender's albedo at ρ = 1 is E/E_t: off 1 by its table's interpolation, most at grazing
    a = [float(cm.albedo(dict(node, color=[1.0] * 3), mu)[0]) for mu in mus]
    assert a[0] < 0.9975 and all(abs(x - 1) < 3e-4 for x in a[1:])
    assert abs(cm.multi_ggx_albedo([1.0], 0.1, 0.02)[0] - 1) > 0.05   # α = 0.01: −5.7 % at the grazing probe


def _cc_material(rho):
    from reference_renderer.scene import Material
    return Material("compensated_conductor", albedo=rho, params={"alpha": 0.3, "eta": 0.0, "k": 0.0})


def test_metallic_refusals_name_the_reason():
    ad = adapters.get("cycles")
    with pytest.raises(NotTranslatable, match="not derived"):
        from fredholm.adapters import cycles_models as cm

        cm.albedo({"node": "metallic", "distribution": "MULTI_GGX", "fresnel": "PHYSICAL_CONDUCTOR"}, 0.5)
    with pytest.raises(NotTranslatable, match="F82 fit"):
        ad.translate("bsdf_furnace", {"bsdf": "compensated_conductor"})   # the case's default n = 1.5


def test_glossy_conductor_row_is_blenders_glossy_definition():
    """cycles:conductor_node=glossy sends bsdf_furnace's conductor (α = 0.3, tint 0.8) as the Glossy BSDF: the
    row's distribution, Roughness √α in float32, colour = the tint. Blender's Glossy has no Fresnel (closure.h:
    bsdf_microfacet_ggx/beckmann_setup leave MicrofacetFresnel::NONE, reflectance 1), so a(μ) is the tint times
    the F ≡ 1 single-scattering albedo: within ERROR_BOUND of Blender's eval with F = 1 integrated directly over
    light directions at the grazing facet and at normal incidence, GGX (exact Λ) and Beckmann (the fitted Λ).
    The row's n and k play no part (the model text says so); the Metallic BSDF's value (with F) is far off."""
    from fredholm.adapters import cycles_models as cm

    one = lambda c: np.ones_like(c)  # noqa: E731
    for dist, name, direct in ((0, "GGX", _blender_ggx_albedo), (1, "BECKMANN", _blender_beckmann_albedo)):
        p = {"distribution": dist, "probes": 8}
        ad = adapters.get("cycles:conductor_node=glossy")
        node = ad.translate("bsdf_furnace", p)["materials"]["m"]
        assert node == dict(node, node="glossy", distribution=name, color=[0.8] * 3,
                            roughness=float(np.float32(np.sqrt(0.3))))
        assert "n and k are ignored" in ad.model_definition("bsdf_furnace", p)
        ex = ad.export("bsdf_furnace", p)
        hardest = min(mu for v in cy.probe_views(ex) for _, _, mu in v.faces)
        alpha = cm.metallic_alpha(node["roughness"])
        for mu in (hardest, 1.0):
            got = cm.albedo(node, mu) / 0.8
            ref = direct(alpha, 1.5, 0.0, mu, F=one)
            assert np.all(np.abs(got - ref) < cm.ERROR_BOUND), (name, mu, got, ref)
        metallic = adapters.get("cycles").expected("bsdf_furnace", p)
        assert np.all(ad.expected("bsdf_furnace", dict(p, eta=3.0, k=2.0)) == ad.expected("bsdf_furnace", p))
        assert np.max(np.abs(metallic / ad.expected("bsdf_furnace", p) - 1)) > 0.5


def test_glossy_mirror_row_is_the_colour():
    """The mirror row under conductor_node=glossy: the Glossy BSDF at Roughness 0 (singular, F ≡ 1), a(μ) =
    colour at every facet."""
    ad = adapters.get("cycles:conductor_node=glossy")
    p = {"bsdf": "mirror", "probes": 8}
    node = ad.translate("bsdf_furnace", p)["materials"]["m"]
    assert node == dict(node, node="glossy", roughness=0.0, color=[0.8] * 3)
    ex = ad.export("bsdf_furnace", p)
    e = ad.expected("bsdf_furnace", p)[0, :, 0]
    for j, v in enumerate(cy.probe_views(ex)):
        if all(mu > 0 for _, _, mu in v.faces) and abs(sum(c for _, c, _ in v.faces) - 1) < 1e-12:
            assert abs(e[j] - 0.8) < 1e-12


def test_fresnel_mix_glass_translation_and_its_closed_form():
    """cycles:glass_node=mix sends the lossless smooth dielectric as a Mix Shader (Fac = Fresnel node, IOR η) of
    a Refraction BSDF and a Glossy BSDF, both Roughness 0: Blender's Fresnel node (svm/fresnel.h) is
    fresnel_dielectric_cos(ω_i·N, η), with 1/η on a back face and N the shading normal turned towards the
    viewer, the exact dielectric F on both sides (1 at total internal reflection, where the Refraction closure is
    0); the sharp Refraction BSDF has no Fresnel of its own and the Glossy F ≡ 1, so each event has weights F
    and 1 − F: the lossless glass, the closed icosphere invisible. On a disk it is refused, as the Glass BSDF."""
    ad = adapters.get("cycles:glass_node=mix")
    p = {"bsdf": "dielectric", "albedo": 1.0, "eta": 1.5, "probes": 8}
    j = ad.translate("bsdf_furnace", p)
    assert j["materials"]["m"] == dict(j["materials"]["m"], node="fresnel_mix", roughness=0.0, ior=1.5)
    assert j["cycles"]["max_bounces"] == 1024
    assert np.array_equal(ad.expected("bsdf_furnace", p), np.ones((1, 10, 3)))
    ex = ad.export("bsdf_furnace", p)
    ex.shapes[0].kind = "disk"
    with pytest.raises(NotTranslatable, match="closed mesh"):
        cy.probe_expected("bsdf_furnace", p, ex, ad.options)


def test_refraction_bsdf_is_walters_transmission_without_fresnel():
    """cycles:glass_node=refraction sends the rough dielectric disk (α = 0.3, η = 1.5) as the Refraction BSDF
    alone (GGX, Roughness √α, IOR η): Blender's closure has MicrofacetFresnel::NONE (transmittance 1, 0 where
    the microfacet reflects totally) and no reflection lobe, so a(±μ) is rough_dielectric's refracted lobe
    without (1 − F) and without 1/e² (transmission_albedo(fresnel=False)): within 1e-4 (the direct rule's
    accuracy) of Blender's eval integrated directly over the valid pairs, from above and below. With the
    Fresnel factor it is 4-10 % lower; the full Glass albedo is far from it at grazing."""
    from fredholm.adapters import cycles_models as cm
    from brdfs import rough_dielectric as rd

    ad = adapters.get("cycles:glass_node=refraction")
    p = {"bsdf": "rough_dielectric", "geometry": "disk", "albedo": 1.0, "probes": 4}
    node = ad.translate("bsdf_furnace", p)["materials"]["m"]
    assert node == dict(node, node="refraction", distribution="GGX", ior=1.5, color=[1.0] * 3,
                        roughness=float(np.float32(np.sqrt(0.3))))
    alpha = cm.metallic_alpha(node["roughness"])
    for mu in (1.0, 0.5, -0.5):
        got = cm.albedo(node, mu)
        ref = _blender_glass_albedo(alpha, 1.5 if mu > 0 else 1 / 1.5, abs(mu), refraction_only=True)
        assert np.all(np.abs(got - ref) < 1e-4), (mu, got, ref)
        with_fresnel = float(np.ravel(rd.transmission_albedo(1.0, (alpha, 1.5), mu))[0])
        ref_f = _blender_glass_albedo(alpha, 1.5 if mu > 0 else 1 / 1.5, abs(mu), refraction_only=True,
                                      fresnel_t=True)
        assert abs(with_fresnel - ref_f) < 1e-4, (mu, with_fresnel, ref_f)
        assert 0.03 < 1 - with_fresnel / ref < 0.2, (mu, with_fresnel, ref)   # measured 0.047, 0.094, 0.070
    parts = [float(np.ravel(f(1.0, (alpha, 1.5), 0.5))[0]) for f in (rd.transmission_albedo, rd.power_albedo)]
    assert 0 < parts[0] < parts[1] < 1   # the refracted part of the power albedo, a reflection added
    with pytest.raises(NotTranslatable, match="singular pass-through"):   # the sphere's only closed form, η = 1
        job("bsdf_furnace", "cycles:glass_node=refraction", bsdf="rough_dielectric", eta=1.0, albedo=1.0)


def test_sharp_glass_translation_and_its_closed_form():
    """The lossless smooth dielectric becomes Cycles' Glass BSDF (Roughness 0, IOR η, white, thin film 0), sent at
    1024 bounces; the closed icosphere is invisible (L_env at every probe, the grazing one across the silhouette
    included); smooth glass on an open mesh has no such closed form and is refused."""
    p = {"bsdf": "dielectric", "albedo": 1.0, "eta": 1.5, "probes": 8}
    j = job("bsdf_furnace", **p)
    assert j["materials"]["m"] == dict(j["materials"]["m"], node="glass", roughness=0.0, ior=1.5, color=[1.0] * 3,
                                       thin_film=0.0)
    assert j["cycles"]["max_bounces"] == j["cycles"]["transmission_bounces"] == 1024
    assert np.array_equal(adapters.get("cycles").expected("bsdf_furnace", p), np.ones((1, 10, 3)))
    ex = adapters.get("cycles").export("bsdf_furnace", p)
    ex.shapes[0].kind = "disk"
    with pytest.raises(NotTranslatable, match="closed mesh"):
        cy.probe_expected("bsdf_furnace", p, ex)


def _blender_glass_albedo(alpha, ior, mu, valid_only=True, nodes=1000, refraction_only=False, fresnel_t=False):
    """a(μ) of Cycles' GGX Glass BSDF transcribed from Blender 5.0's source (closure/bsdf_microfacet.h
    bsdf_microfacet_eval: reflection F D/(4 μ_v), refraction (1 − F) D ior²|h·ω_v||h·ω_l|/(μ_v |ior ω_l + ω_v|²),
    both over 1 + Λ_v + Λ_l; bsdf_util.h fresnel_dielectric_cos), view at cos θ = μ > 0 and ior relative to its
    side, integrated directly over light directions on both hemispheres (tensor Gauss–Legendre in cos θ and φ,
    kinks not split: about 1e-4). valid_only keeps the refraction pairs whose microfacet faces the view and
    not the light (Walter's); Blender's eval does not check that (a TODO in its source). refraction_only: the
    Refraction BSDF's eval instead (microfacet_fresnel's NONE case: transmittance 1, 0 where the microfacet
    reflects totally; no reflection lobe); with fresnel_t the glass's refracted lobe alone (1 − F)."""
    a2 = alpha * alpha
    lam = lambda c: 0.5 * (np.sqrt(1 + a2 * np.maximum(1 / (c * c) - 1, 0)) - 1)  # noqa: E731

    def fresnel(c):
        c = np.abs(c)
        g2 = ior * ior - 1 + c * c
        g = np.sqrt(np.maximum(g2, 0))
        A, B = (g - c) / (g + c), (c * (g + c) - 1) / (c * (g - c) + 1)
        return np.where(g2 < 0, 1.0, 0.5 * A * A * (1 + B * B))

    wi = np.array([np.sqrt(1 - mu * mu), 0.0, mu])
    x, w = np.polynomial.legendre.leggauss(nodes)
    C, P = np.meshgrid((x + 1) / 2, np.pi * (x + 1), indexing="ij")
    W = np.outer(w / 2, w * np.pi)
    total = 0.0
    for sign in ((-1.0,) if refraction_only else (1.0, -1.0)):
        s = np.sqrt(1 - C * C)
        wo = np.stack([s * np.cos(P), s * np.sin(P), sign * C], -1)
        H = -(ior * wo + wi) if sign < 0 else wo + wi
        L = np.linalg.norm(H, axis=-1)
        H = H / L[..., None]
        D = a2 / (np.pi * (1 + (a2 - 1) * H[..., 2] ** 2) ** 2)
        hi, ho = H @ wi, np.sum(H * wo, -1)
        if sign > 0:
            val = fresnel(hi) * D / (4 * mu)
        else:
            T = np.where(fresnel(hi) == 1.0, 0.0, 1.0) if refraction_only and not fresnel_t else 1 - fresnel(hi)
            val = T * D / mu * (ior / L) ** 2 * np.abs(hi * ho)
            if valid_only:
                m = H * np.sign(H[..., 2:3])
                val = np.where((m @ wi > 0) & (np.sum(m * wo, -1) < 0), val, 0.0)
        total += np.sum(val / (1 + lam(mu) + lam(C)) * W)
    return float(total)


def test_rough_glass_is_walters_without_the_radiance_scaling():
    """bsdf_furnace's disk with the rough dielectric (α = 0.3, η = 1.5) becomes Cycles' Glass BSDF, GGX,
    Roughness √α in float32, IOR η; cycles_models.albedo (rough_dielectric's power-albedo quadrature: the lobes
    without 1/e²) matches Blender's eval transcribed and integrated directly over the valid pairs within the
    direct rule's 1e-4, from above and below; over all pairs (Blender's eval as written) it would be 2–9 %
    higher, and fredholm's radiance albedo (with 1/e²) is far from both. The sphere is refused."""
    from fredholm.adapters import cycles_models as cm
    from brdfs import rough_dielectric as rd

    p = {"bsdf": "rough_dielectric", "geometry": "disk", "albedo": 1.0, "probes": 4}
    node = job("bsdf_furnace", **p)["materials"]["m"]
    assert node == dict(node, node="glass", distribution="GGX", ior=1.5, color=[1.0] * 3, thin_film=0.0)
    assert node["roughness"] == float(np.float32(np.sqrt(0.3)))
    alpha = cm.metallic_alpha(node["roughness"])
    for mu in (1.0, 0.5, -0.5):
        got = cm.albedo(node, mu)
        ior = 1.5 if mu > 0 else 1 / 1.5
        ref = _blender_glass_albedo(alpha, ior, abs(mu))
        assert np.all(np.abs(got - ref) < 1e-4), (mu, got, ref)
        assert _blender_glass_albedo(alpha, ior, abs(mu), valid_only=False) - ref > 0.015   # measured 0.020, 0.089, 0.028
        assert abs(float(np.ravel(rd.albedo(1.0, [alpha, 1.5], mu))[0]) - ref) > 0.1
    with pytest.raises(NotTranslatable, match="geometry=disk"):
        job("bsdf_furnace", bsdf="rough_dielectric", eta=1.0, albedo=1.0)

