"""Spectral rendering: spectra and their JSON syntax, the wavelength sampling weights, the XYZ/sRGB path
against colour-science, the device's spectrum and CMF evaluation (at 360 and 830 nm), the spectral EXR layout,
and the spectral cases in fp32 and fp64 (including the rejection of the ρ-averaged answer)."""

import json
import warnings

import numpy as np
import pytest

from analytic_cases import colorchecker_furnace, narrowband_sphere, spectral_sphere
from fredholm import gate
from reference_renderer import exr, spectra
from reference_renderer.errors import InputError
from reference_renderer.moments import Moments
from reference_renderer.render import render
from reference_renderer.scene import scene_from_dict

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    import colour


# ---------------------------------------------------------------------------------------------------------------
# host spectra


def test_spectrum_kinds_and_jumps():
    s = spectra.steps([550], [0.9, 0.1])
    assert s(549.999) == 0.9 and s(550.0) == 0.1 and s(360) == 0.9 and s(830) == 0.1
    ln = spectra.line(360.5, 1.0, 2.0)
    assert ln(360.0) == 2.0 and ln(360.99) == 2.0 and ln(361.0) == 0.0 and ln(359) == 0.0
    assert spectra.constant(0.3)(np.array([360.0, 830.0])).tolist() == [0.3, 0.3]
    cc = spectra.colorchecker(0)
    sd = colour.SDS_COLOURCHECKERS[spectra.CHECKER]["dark skin"]
    assert np.array_equal(cc(sd.wavelengths), sd.values)   # exact at colour-science's nodes, linear between
    for lam in (402.5, 555.0, 779.0):
        assert cc(lam) == pytest.approx(float(np.interp(lam, sd.wavelengths, sd.values)), rel=1e-12)
    for name in ("D65", "A", "FL2", "FL11"):
        assert spectra.xyz_of_spectrum(spectra.illuminant(name))[1] == pytest.approx(1.0, rel=1e-12)
    bb = spectra.blackbody(5000)
    assert spectra.xyz_of_spectrum(bb)[1] == pytest.approx(1.0, rel=1e-12)


def test_integration_is_exact_for_lines_and_converged_for_rational():
    # a 1-nm box at 550.5: ∫ ȳ over [550, 551] of the linear interpolant = (ȳ(550) + ȳ(551))/2
    lam, v = spectra.cmf_table()
    ln = spectra.line(550.5, 1.0, 1.0)
    y = spectra.integrate(lambda l: ln(l) * spectra.cmf(l)[..., 1], ln.breakpoints())
    assert y == pytest.approx(0.5 * (v[190, 1] + v[191, 1]), rel=1e-14)
    # the rational integrand of the interior sphere with a linearly varying albedo: order 8 vs 16
    rho = spectra.tabulated([360, 830], [0.0, 0.95])
    f = lambda l: 1 / (1 - rho(l))  # noqa: E731
    a, b = spectra.xyz_of(f, order=8), spectra.xyz_of(f, order=16)
    assert np.allclose(a, b, rtol=1e-12, atol=0)


def test_xyz_and_srgb_against_colour_science():
    """The film's XYZ of a reflectance under D65 equals colour-science's 'Integration' method at 1 nm up to
    the trapezoid-vs-exact difference of the linear interpolants, and sRGB is colour's matrix."""
    rho = spectra.colorchecker(14)
    d65 = spectra.illuminant("D65")
    shape = colour.SpectralShape(360, 830, 1)
    mine = spectra.xyz_of(lambda l: rho(l) * d65(l), np.r_[rho.breakpoints(), d65.breakpoints()])
    sd = colour.SpectralDistribution(rho(np.arange(360, 831.0)), np.arange(360, 831.0))
    ill = colour.SpectralDistribution(d65(np.arange(360, 831.0)), np.arange(360, 831.0))
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"].copy().align(shape)
    ref = colour.sd_to_XYZ(sd, cmfs, ill, method="Integration") / 100
    assert np.allclose(mine, ref, rtol=2e-3)
    xyz = np.array([0.3, 0.4, 0.2])
    ref_rgb = colour.XYZ_to_RGB(xyz, colour.RGB_COLOURSPACES["sRGB"], chromatic_adaptation_transform=None,
                                apply_cctf_encoding=False)
    assert np.allclose(spectra.xyz_to_linear_srgb(xyz), ref_rgb, rtol=1e-12)
    # a white reflectance gives RGB (1, 1, 1) in an RGB render
    assert np.allclose(spectra.reflectance_to_rgb(spectra.constant(1.0)), 1.0, atol=2e-3)


def test_json_syntax_and_one_line_errors():
    base = {"materials": {"w": {"type": "lambert", "albedo": {"spectrum": "colorchecker", "patch": "dark skin"}}},
            "shapes": [{"type": "sphere", "orientation": "inward", "material": "w",
                        "emission": {"radiance": {"spectrum": "blackbody", "temperature": 3000}}}]}
    sc = scene_from_dict(json.loads(json.dumps(base)))
    assert sc.spectral
    again = scene_from_dict(json.loads(json.dumps(sc.to_dict())))
    assert again.materials["w"].albedo(500.0) == sc.materials["w"].albedo(500.0)
    bad = [
        ({"spectrum": "line", "center": 550, "width": 0, "value": 1}, "width"),
        ({"spectrum": "steps", "edges": [500], "values": [0.5]}, "values"),
        ({"spectrum": "illuminant", "name": "D50"}, "name"),
        ({"spectrum": "colorchecker", "patch": 24}, "patch"),
        ({"spectrum": "steps", "edges": [500], "values": [0.5, 1.5]}, "albedo"),
        ({"spectrum": "rainbow"}, "spectrum"),
        ({"spectrum": "constant", "value": 0.5, "colour": 1}, "colour"),
    ]
    for spec, field in bad:
        d = json.loads(json.dumps(base))
        d["materials"]["w"]["albedo"] = spec
        with pytest.raises(InputError) as e:
            scene_from_dict(d)
        assert field in str(e.value) and "\n" not in str(e.value)
    d = json.loads(json.dumps(base))
    d["materials"]["w"]["albedo"] = [0.2, 0.5, 0.3]   # an RGB triple has no spectrum
    with pytest.raises(InputError, match="materials.w.albedo"):
        scene_from_dict(d)


# ---------------------------------------------------------------------------------------------------------------
# device: wavelength sampling, spectra and CMFs at the range's ends


UNIFORM_CDF = np.linspace(0.0, 1.0, 471)


def _device_eval(dev, precision, u, lam, spec, cdf=UNIFORM_CDF):
    """Run spectrum.cl and film.cl's functions on arrays: hero wavelengths of u (and their weights 1/(4p)) drawn
    from the wavelength CDF `cdf`, a spectrum and the CMFs at lam."""
    import pyopencl as cl

    from reference_renderer.features import KERNELS

    src = "\n".join((KERNELS / f).read_text() for f in ("real.cl", "spectrum.cl", "film.cl")) + """
    __kernel void probe(__global const real* u, __global real* heros, __global const real* lam,
                        __global const real* table, __global const real* cmf, __global real* out,
                        __global const real* cdf, __global real* weights) {
        int i = get_global_id(0);
        spec w;
        spec h = sample_wavelengths(cdf, u[i], &w);
        heros[4 * i] = h.x; heros[4 * i + 1] = h.y; heros[4 * i + 2] = h.z; heros[4 * i + 3] = h.w;
        weights[4 * i] = w.x; weights[4 * i + 1] = w.y; weights[4 * i + 2] = w.z; weights[4 * i + 3] = w.w;
        spec l4 = spec_fill(lam[i]);
        spec v = spectrum_eval4(table, 0, l4);
        real3 c = cmf_at(cmf, lam[i]);
        out[4 * i] = v.x; out[4 * i + 1] = c.x; out[4 * i + 2] = c.y; out[4 * i + 3] = c.z;
    }"""
    opts = ["-DSPECTRAL"] + (["-DREAL_FP64"] if precision == "f64" else ["-cl-single-precision-constant"])
    prg = cl.Program(dev.context, src).build(options=opts)
    dt = np.float64 if precision == "f64" else np.float32
    mf = cl.mem_flags
    table, _ = spectra.pack_table([spec])
    ins = [np.asarray(a, dt) for a in (u, lam, table, spectra.pack_cmf(), cdf)]
    bufs = [cl.Buffer(dev.context, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=a) for a in ins]
    heros, out, wts = np.empty(4 * len(u), dt), np.empty(4 * len(lam), dt), np.empty(4 * len(u), dt)
    dh, do, dw = (cl.Buffer(dev.context, mf.WRITE_ONLY, a.nbytes) for a in (heros, out, wts))
    prg.probe(dev.queue, (len(u),), None, bufs[0], dh, bufs[1], bufs[2], bufs[3], do, bufs[4], dw)
    for h, d in ((heros, dh), (out, do), (wts, dw)):
        cl.enqueue_copy(dev.queue, h, d)
    return heros.reshape(-1, 4).astype(np.float64), out.reshape(-1, 4).astype(np.float64), \
        wts.reshape(-1, 4).astype(np.float64)


@pytest.mark.parametrize("precision", ["f32", "f64"])
def test_device_wavelengths_spectra_and_cmfs(dev, precision):
    if precision == "f64" and not dev.fp64:
        pytest.skip("no fp64")
    rng = np.random.default_rng(3)
    n = 4096
    u = np.concatenate([[0.0, 1 - 2.0 ** -24, 0.25, 0.75 - 2.0 ** -24], rng.random(n - 4)])
    lam = np.concatenate([[360.0, 830.0, 549.5, 550.0], rng.uniform(360, 830, n - 4)])
    spec = spectra.tabulated([360, 360, 549.5, 549.5, 830, 830], [0, 1, 1, 0.25, 0.5, 0])
    heros, out, wts = _device_eval(dev, precision, u, lam, spec)
    assert np.isfinite(heros).all() and np.isfinite(out).all()
    # with the uniform CDF, hero wavelengths are plain hero sampling: in [360, 830], offsets of exactly 470/4 nm
    # modulo the range, weight 470/4
    assert heros.min() >= 360 and heros.max() < 830 + 1e-3
    d = (heros - heros[:, :1]) % 470
    assert np.allclose(d, [0, 117.5, 235, 352.5], atol=2e-3)
    assert np.allclose(wts, 470 / 4, rtol=1e-4 if precision == "f32" else 1e-12)
    # each λ_j alone is uniform on [360, 830): equal counts in 47 bins (χ², 46 dof, far tail)
    from scipy import stats

    for j in range(4):
        c = np.histogram(heros[4:, j], bins=47, range=(360, 830))[0]
        assert stats.chisquare(c).pvalue > 1e-6
    rtol = 1e-5 if precision == "f32" else 1e-12
    host = spec(lam)
    host[lam >= 830] = spec.values[-1]
    assert np.allclose(out[:, 0], host, rtol=rtol, atol=rtol)
    ref = spectra.cmf(lam) / spectra.y_integral()
    assert np.allclose(out[:, 1:], ref, rtol=rtol, atol=1e-7 if precision == "f32" else 1e-14)


@pytest.mark.parametrize("precision", ["f32", "f64"])
def test_importance_sampled_wavelengths(dev, precision):
    """Wavelengths drawn from the CDF the host builds for a 1-nm line at 829.5 nm (the narrowband case's
    emitter, spectra.wavelength_cdf): each hero λ_j alone follows the pdf (χ² over its 1-nm bins, the line's bin holding
    most of the mass), its weight is 1/(4 p(λ_j)) of its bin, and the four stay stratified, one per quarter of
    probability. So Σ_j w_j f(λ_j) estimates ∫ f: checked for f = the line times ȳ against its exact integral."""
    if precision == "f64" and not dev.fp64:
        pytest.skip("no fp64")
    from scipy import stats

    line = spectra.line(829.5, 1.0, 50.0)
    cdf = spectra.wavelength_cdf([line])
    p = np.diff(cdf)
    assert p[469] > 0.7 and p.min() >= spectra.DEFENSIVE / 470 * (1 - 1e-12)
    n = 1 << 16
    u = (np.arange(n) + np.random.default_rng(5).random(n)) / n   # stratified, so the χ² test is a strict one
    heros, _, wts = _device_eval(dev, precision, u, np.full(n, 500.0), spectra.constant(1.0), cdf)
    assert heros.min() >= 360 and heros.max() <= 830
    for j in range(4):
        c = np.histogram(heros[:, j], bins=470, range=(360, 830))[0]
        assert stats.chisquare(c, n * p).pvalue > 1e-6
        b = np.minimum((heros[:, j] - 360).astype(int), 469)
        assert np.allclose(wts[:, j], 1 / (4 * p[b]), rtol=1e-4 if precision == "f32" else 1e-9)
    # stratified in probability: the CDF at λ_j minus j/4 is the hero's own u, modulo 1 (a circular distance);
    # fp32 resolves λ near 830 nm to 2⁻²⁴ · 830 ≈ 5e-5 nm, which the line's bin (p ≈ 0.75 per nm) turns into 4e-5
    cum = np.interp(heros, np.arange(360, 831), cdf)
    d = ((cum - np.arange(4) / 4) - cum[:, :1] + 0.5) % 1 - 0.5
    assert np.abs(d).max() < (2e-4 if precision == "f32" else 1e-9)
    est = (wts * line(heros) * spectra.cmf(heros)[..., 1]).sum(1)
    exact = spectra.integrate(lambda l: line(l) * spectra.cmf(l)[..., 1], line.breakpoints())
    assert est.mean() == pytest.approx(exact, rel=5 * est.std() / np.sqrt(n) / exact + 1e-6)


@pytest.mark.parametrize("precision,bits", [("f32", 24), ("f64", 32)])
def test_packed_wavelength_cdf_is_on_the_random_numbers_grid(precision, bits):
    """The packed CDF is a multiple of the random numbers' resolution (rng.cl: 24 bits in fp32, 32 in fp64), held
    exactly in the device's precision, so a bin's probability is exactly the p its weight uses."""
    from reference_renderer.pack import pack

    pk = pack(narrowband_sphere.scene(center=829.5, width_nm=1.0), precision)
    c = np.asarray(pk.reals["lambda_cdf"], np.float64)
    k = c * 2.0 ** bits
    assert np.array_equal(k, np.round(k)) and c[0] == 0 and c[-1] == 1 and np.all(np.diff(c) > 0)
    assert np.diff(c).max() > 0.5   # the line's bin holds most of the mass


def test_wavelength_estimator_weight_is_one_over_pdf(dev):
    """A constant spectral radiance 1 seen directly (max_depth 0): every sample's X, Y, Z is
    Σ_j x̄(λ_j)/(4 p(λ_j) ∫ȳ), whose expectation is ∫x̄/∫ȳ, Y = 1 exactly in expectation; the per-sample spread
    of Y is that of the stratified, importance-sampled hero estimator (measured here against its float64
    value)."""
    sc = spectral_sphere.scene(rho="constant", rho_hi=0.0, max_depth=0, width=16, height=16)
    r = render(sc, 1024, seed=5, device=dev)
    m, se = r.moments.image_mean()
    e = spectra.xyz_of(lambda l: np.ones_like(l))
    assert e[1] == pytest.approx(1.0, rel=1e-13)
    assert np.all(np.abs(m - e) < 5 * se), (m, e, se)
    # the hero estimator's variance in float64 on the host: Var[Σ_j ȳ(λ_j) / (4 p(λ_j))]/∫ȳ² for u uniform,
    # λ_j = C⁻¹((u + j/4) mod 1) with the scene's CDF (a constant emitter: p ∝ x̄ + ȳ + z̄ with a uniform share)
    cdf = spectra.wavelength_cdf([spectra.constant(1.0)])
    lam, pb = spectra.sample_wavelengths(cdf, (np.arange(200000) + 0.5) / 200000)
    y = (spectra.cmf(lam)[..., 1] / (4 * pb)).sum(1) / spectra.y_integral()
    assert y.mean() == pytest.approx(1.0, rel=1e-6)
    s_dev = np.sqrt(r.moments.variance[..., 1].mean())
    assert s_dev == pytest.approx(y.std(), rel=0.05)


# ---------------------------------------------------------------------------------------------------------------
# cases: fp32 and fp64, averaged ρ rejected, ends of the range


@pytest.mark.parametrize("precision", ["f32", "f64"])
def test_spectral_step_sphere_and_averaged_rejected(dev, precision):
    c = gate.Check("step", "spectral_sphere", {"max_depth": 3, "nee": True}, precision, 256)
    r = render(spectral_sphere.scene(**c.params), c.spp, seed=21, precision=precision, device=dev)
    res = gate.judge(c, r.moments, 1e-4, 0.0)
    assert res.passed, res.as_dict()
    avg = gate.Check("avg", "spectral_sphere", {**c.params, "solution": "averaged"}, precision, 256)
    bad = gate.judge(avg, r.moments, 1e-4, 0.0)
    assert not bad.passed and abs(bad.z) > 50
    y_spec = spectral_sphere.expected_xyz(**c.params)[1]
    y_avg = spectral_sphere.expected_xyz(**avg.params)[1]
    assert abs(y_avg / y_spec - 1) > 0.15   # at depth 3; unbounded: 64 % lower
    assert spectral_sphere.expected_xyz(solution="averaged")[1] / spectral_sphere.expected_xyz()[1] < 0.4


@pytest.mark.parametrize("precision", ["f32", "f64"])
def test_narrow_lines_at_the_ends_and_colorchecker(dev, precision):
    for i, p in enumerate(({"center": 360.5, "width_nm": 1.0}, {"center": 829.5, "width_nm": 1.0},
                           {"center": 600.0, "width_nm": 2.0, "rho": 0.9})):
        c = gate.Check("line", "narrowband_sphere", p, precision, 512)
        r = render(narrowband_sphere.scene(**p), c.spp, seed=40 + i, precision=precision, device=dev)
        res = gate.judge(c, r.moments, 1e-4, 0.0)
        assert res.passed and res.nan_count == 0 and res.inf_count == 0, res.as_dict()
    c = gate.Check("cc", "colorchecker_furnace", {"patch": 5}, precision, 512)
    r = render(colorchecker_furnace.scene(**c.params), c.spp, seed=9, precision=precision, device=dev)
    res = gate.judge(c, r.moments, 1e-4, 0.0)
    assert res.passed and res.extra["delta_e"] <= res.extra["delta_e_bound"], res.as_dict()
    assert res.extra["delta_e_method_gap"] < 0.06
    # a renderer that gives no variance (exr:DIR of a pbrt image): the bound comes from the spread between the
    # fully covered pixels, finite, and judges the same way; a 2 % error in one channel is still found
    blind = Moments(r.moments.n, r.moments.mean, np.full_like(r.moments.m2, np.nan), r.moments.nan, r.moments.inf)
    d = colorchecker_furnace.delta_e(blind, 3.9, **c.params)
    assert d["delta_e_sigma_from"] == "between-pixel spread" and np.isfinite(d["delta_e_bound"])
    assert d["delta_e"] <= d["delta_e_bound"], d
    tinted = Moments(r.moments.n, r.moments.mean * [1.02, 1.0, 1.0], blind.m2, r.moments.nan, r.moments.inf)
    t = colorchecker_furnace.delta_e(tinted, 3.9, **c.params)
    assert t["delta_e"] > t["delta_e_bound"], t


# ---------------------------------------------------------------------------------------------------------------
# EXR: the Fichet et al. 2021 layout, round trip through the CLI


def test_spectral_exr_round_trip_and_naming(tmp_path, dev):
    import OpenEXR

    from fredholm.cli import main

    scene = spectral_sphere.scene(width=4, height=4).to_dict()
    scene["film"] = {"mode": "spectral", "bins": 47}
    sp = tmp_path / "s.json"
    sp.write_text(json.dumps(scene))
    a, b, ab = tmp_path / "a.exr", tmp_path / "b.exr", tmp_path / "ab.exr"
    assert main(["render", str(sp), "--samples", "0:32", "--out", str(a)]) == 0
    assert main(["render", str(sp), "--samples", "32:64", "--out", str(b)]) == 0
    assert main(["merge", str(a), str(b), "--out", str(ab)]) == 0
    f = OpenEXR.File(str(a), separate_channels=True)
    names = set(f.channels())
    h = f.header()
    assert h["spectralLayoutVersion"] == "1.0" and "emissiveUnits" in h
    s0 = sorted(n for n in names if n.startswith("S0."))
    assert len(s0) == 47 and "S0.365,000000nm" in s0 and "S0.825,000000nm" in s0
    # the names parse with colour-science's reader pattern for this layout, to the bin centres
    import re

    from colour.io.fichet2021 import PATTERN_FICHET2021, match_groups_to_nm

    pat = re.compile(rf"^(S[0-3])\.*{PATTERN_FICHET2021}$")
    got = sorted(match_groups_to_nm(m.group(2), m.group(4) or "", m.group(5)) for m in map(pat.match, s0))
    assert np.allclose(got, spectra.bin_centers(47))
    for k in ("X", "Y", "Z", "R", "G", "B", "var.X", "n.S0.365,000000nm"):
        assert k in names
    ma, meta = exr.read(a)
    assert meta["channels"][:3] == ["X", "Y", "Z"] and ma.mean.shape == (4, 4, 50)
    mab, _ = exr.read(ab)
    mb, _ = exr.read(b)
    merged = ma.merge(mb)
    assert np.allclose(mab.mean, merged.mean, rtol=2 ** -40) and np.array_equal(mab.n, merged.n)
    # the bins against the closed form: (1/w)∫_bin 1/(1 − ρ) dλ, pooled over pixels (z-test, loose level)
    rho = spectral_sphere.albedo(spectral_sphere.params())
    e = spectra.bin_means(lambda l: 1 / (1 - rho(l)), 47, rho.breakpoints())
    m, se = mab.image_mean()
    z = (m[3:] - e) / se[3:]
    assert np.all(np.abs(z) < 5), z
    # RGB channels are the linear sRGB of the mean XYZ
    rgb = np.stack([np.asarray(f.channels()[k].pixels, np.float64) for k in "RGB"], -1)
    assert np.allclose(rgb, spectra.xyz_to_linear_srgb(ma.mean[..., :3]), rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("max_depth", [-1, 0, 2])
def test_wavelength_pdf_follows_the_albedo(max_depth):
    """With the materials' albedos the pdf's non-uniform part is the emitters' one times S_k(ρ̂) = Σ_{j≤k} ρ̂^j
    (1/(1 − ρ̂) unbounded), the radiance of a closed enclosure: for the step albedo (0.9 below 550 nm, 0.1 above)
    a bin below the edge gains S_k(0.9)/S_k(0.1) over one above, relative to the emitter-only pdf. A white
    material is capped (ALBEDO_CAP), so that its flat factor leaves the pdf as it was; and the packed scene carries
    this CDF."""
    from analytic_cases import spectral_sphere
    from reference_renderer.pack import pack

    a = spectra.DEFENSIVE
    emit = [spectra.constant(1.0)]
    step = spectra.steps([550.0], [0.9, 0.1])
    q = lambda cdf: (np.diff(cdf) - a / 470) / (1 - a)  # noqa: E731
    qe, qa = q(spectra.wavelength_cdf(emit)), q(spectra.wavelength_cdf(emit, albedo=[step], max_depth=max_depth))
    S = (lambda r: 1 / (1 - r)) if max_depth < 0 else (lambda r: (1 - r ** (max_depth + 1)) / (1 - r))
    r = qa / qe
    below, above = r[:189], r[191:]   # bins [360, 549) and [551, 830)
    assert np.allclose(below, below[0], rtol=1e-9) and np.allclose(above, above[0], rtol=1e-9)
    assert below[0] / above[0] == pytest.approx(S(0.9) / S(0.1), rel=1e-9)
    white = spectra.wavelength_cdf(emit, albedo=[spectra.constant(1.0), step])
    assert np.allclose(white, spectra.wavelength_cdf(emit), rtol=0, atol=1e-15)
    sc = spectral_sphere.scene(max_depth=max_depth) if max_depth >= 0 else spectral_sphere.scene()
    packed = pack(sc, "f64").reals["lambda_cdf"]
    assert np.array_equal(packed, spectra.wavelength_cdf(emit, grid=2.0 ** -32, albedo=[step], max_depth=max_depth))


def test_colorchecker_bound_credits_float32_rounding_only():
    """A noise-free render whose only error is its float32 storage (an RGB renderer's EXR carried into XYZ, each
    channel one ulp off) sits within the ΔE2000 bound, though above the method gap alone; an error of 1e-5 in one
    channel, away from colour-science's value, is still found."""
    p = colorchecker_furnace.params(patch=5)
    exact = colorchecker_furnace.expected(**p)[..., :3]
    to_rgb = spectra.xyz_to_srgb_matrix()
    rgb = (exact @ to_rgb.T).astype(np.float32)
    n = np.full(exact.shape, 4096, np.uint64)
    zero = np.zeros(exact.shape, np.uint64)

    def judged(image):
        m = Moments(n, image, np.zeros_like(image), zero, zero)
        return colorchecker_furnace.delta_e(m, 4.5, expected=exact, **p)

    above_gap = 0
    for direction in (np.inf, -np.inf):
        off = np.nextafter(rgb, np.float32(direction)).astype(np.float64) @ np.linalg.inv(to_rgb).T
        d = judged(off)
        assert d["delta_e"] <= d["delta_e_bound"], d
        above_gap += d["delta_e"] > d["delta_e_method_gap"]
    assert above_gap >= 1   # the floor is what lets the rounded image pass
    assert 0 < judged(exact)["delta_e_float32_floor"] < 1e-4
    for k in range(3):   # (the bound is a triangle inequality: an error towards colour-science's value can
        # pass it, so each channel is pushed both ways and the way away must fail)
        bad = [judged(exact * (1 + s * 1e-5 * np.eye(3)[k])) for s in (1, -1)]
        assert any(b["delta_e"] > b["delta_e_bound"] for b in bad), (k, bad)
