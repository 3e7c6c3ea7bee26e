"""The statistical correctness gate (`fredholm check`, `make check`).

Each check renders one analytic case (analytic_cases/) at one setting and precision and judges it against the
case's float64 closed form with tests that can fail:

- a whole-image test of the mean over pixels against the expected mean (catches a uniform bias); its standard
  error comes from the per-pixel variances (independent pixels), or, for a case whose closed form is an area
  mean over randomly placed probes (PER_PIXEL = False), from the spread between probes;
- per-pixel tests with a Holm–Šidák step-down correction (catch a local bias). When a pixel has fewer than
  MIN_TILE_SAMPLES (65536) samples, consecutive pixels are pooled into tiles of at least that many samples, so
  that the normal approximation holds at the far tail the correction asks for;
- failure on any NaN or Inf sample;
- a tail index of the check's samples from the tracer's magnitude histogram (fredholm/tails.py): below 2.5 the
  check is judged heavy-tailed, not biased, and fails.

Each check is rendered as the two independent halves of its sample range, merged for the tests above; the
halves give the run's variance calibration (fredholm/calibration.py), one more test: the per-pixel variances
every z divides by must be the variances of the pixel means.

One family-wise false-alarm budget α (1e-3 by default) is split by Šidák over all the tests of a run (two per
judged channel of each check, the variance calibration and the convergence check). Each check reports the smallest relative bias its whole-image test detects
with probability 0.9 at its sample count. The convergence check renders the interior sphere at a geometric
series of sample counts over independent seeds and fits the slope of log RMSE against log N: −½ for an
unbiased Monte Carlo estimator; a plateau (slope above −0.4) means bias.

Spectral cases (a module with CHANNELS = (0, 1, 2)) are judged on X, Y and Z, and a check with distinct colour
channels (a case's ``channels(**params)`` hook: the RGB interior sphere) on R, G and B, each channel with its own
whole-image and per-pixel tests (so such a check counts six tests in the Šidák split); a case with a
``delta_e`` hook (colorchecker_furnace) must also keep its ΔE2000 against colour-science below the bound its
noise sets. The RGB-versus-spectral comparison (``rgb_vs_spectral``) is a report row: the same scene rendered
with an RGB film (spectra reduced to linear sRGB) and with the spectral film, beside the per-λ closed form.
"""

from __future__ import annotations

import json
import math
import sys
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import analytic_cases
from reference_renderer.errors import InputError

from . import calibration, cluster, tails
from .brdf_names import result_ids
from .stats import Z_POWER  # noqa: F401  (re-exported: gate.Z_POWER)
from .stats import ROUNDING, holm_sidak, min_detectable_bias, p_values, satterthwaite, sidak_level, z_critical, z_test

# Samples per per-pixel test. The per-sample distributions are right-skewed (rare large NEE or roulette
# contributions), so the z of a small pool has a heavy left tail: with 4096 samples a tile of the generalized
# furnace reached z = −5.45 on correct code (one false alarm in 36 quick-gate runs). The skewness of a mean falls
# as 1/√n; pools of 65536 samples keep the far tail the Holm–Šidák threshold looks at close to normal.
MIN_TILE_SAMPLES = 65536


@dataclass(frozen=True)
class Check:
    label: str
    case: str
    params: dict
    precision: str
    spp: int


def _c(label, case, spp, precision="f32", **params):
    return Check(label, case, params, precision, spp)


QUICK = [
    _c("sphere_rho0.5_rr", "interior_sphere", 4096, rho=0.5, width=64, height=64),
    _c("sphere_rho0.5_rr_f64", "interior_sphere", 4096, "f64", rho=0.5, width=64, height=64),
    _c("sphere_rho0.8_nee", "interior_sphere", 1024, rho=0.8, nee=True, width=64, height=64),
    _c("sphere_rho0.8_nee_f64", "interior_sphere", 1024, "f64", rho=0.8, nee=True, width=64, height=64),
    _c("sphere_rho0.7_depth3_nee", "interior_sphere", 256, rho=0.7, max_depth=3, rr="off", nee=True, width=32,
       height=32),
    _c("sphere_rho0.99_stiff", "interior_sphere", 256, rho=0.99, width=32, height=32),
    _c("sphere_scale1e-4", "interior_sphere", 256, rho=0.7, nee=True, radius=1e-4, width=32, height=32),
    _c("sphere_scale1e4", "interior_sphere", 256, rho=0.7, nee=True, radius=1e4, width=32, height=32),
    _c("cap", "interior_cap", 16384),
    _c("cap_f64", "interior_cap", 16384, "f64"),
    _c("cap_depth2", "interior_cap", 16384, max_depth=2, nee=False),
    _c("point", "interior_point", 16384),
    _c("point_f64", "interior_point", 16384, "f64"),
    _c("point_depth2", "interior_point", 16384, max_depth=2),
    _c("integrating_sphere", "integrating_sphere", 16384),
    _c("integrating_sphere_f64", "integrating_sphere", 16384, "f64"),
    _c("integrating_sphere_depth3", "integrating_sphere", 16384, max_depth=3, nee=False),
    _c("integrating_sphere_rho0.99_port0.2", "integrating_sphere", 16384, rho=0.99, port=0.2),
    _c("generalized_furnace", "generalized_furnace", 512),
    _c("generalized_furnace_f64", "generalized_furnace", 512, "f64"),
    _c("generalized_furnace_bsdf_only", "generalized_furnace", 512, nee=False),
    _c("generalized_furnace_scale1e4", "generalized_furnace", 256, scale=1e4),
    _c("generalized_furnace_scale1e-4", "generalized_furnace", 256, scale=1e-4),
    # the box's σ is the between-probe spread, mostly the indirect light's variation over the walls: many probes
    # with few samples each test the mean more tightly than few probes with many (65536 × 16 against 4096 × 256,
    # the same samples: detectable bias 0.40 % against 1.2 %, at depth 2 0.35 % against 1.2 %)
    _c("box", "closed_box", 16, probes=65536),
    _c("box_f64", "closed_box", 16, "f64", probes=65536),
    _c("box_depth2", "closed_box", 16, max_depth=2, probes=65536),
    _c("furnace", "convex_furnace", 256),
    _c("furnace_f64", "convex_furnace", 256, "f64"),
    _c("furnace_bsdf_only", "convex_furnace", 256, nee=False),
    _c("furnace_white_invisible", "convex_furnace", 16, rho=1.0),
    _c("ff_disk_nee", "form_factors", 262144, geometry="disk", nee=True),
    _c("ff_disk_bsdf", "form_factors", 2097152, geometry="disk", nee=False),
    _c("ff_parallel_nee", "form_factors", 262144, geometry="parallel_rect", nee=True),
    _c("ff_parallel_bsdf", "form_factors", 2097152, geometry="parallel_rect", nee=False),
    _c("ff_perpendicular_nee", "form_factors", 262144, "f64", geometry="perpendicular_rect", nee=True),
    _c("ff_perpendicular_bsdf", "form_factors", 2097152, geometry="perpendicular_rect", nee=False),
    _c("bsdf_furnace_lambert", "bsdf_furnace", 16384, bsdf="lambert"),
    _c("bsdf_furnace_oren_nayar", "bsdf_furnace", 16384, bsdf="oren_nayar"),
    _c("bsdf_furnace_phong", "bsdf_furnace", 16384, bsdf="phong"),
    _c("bsdf_furnace_phong_bsdf_only", "bsdf_furnace", 16384, bsdf="phong", nee=False),
    _c("bsdf_furnace_ggx", "bsdf_furnace", 16384, bsdf="conductor"),
    _c("bsdf_furnace_ggx_f64", "bsdf_furnace", 16384, "f64", bsdf="conductor"),
    _c("bsdf_furnace_beckmann_metal", "bsdf_furnace", 16384, bsdf="conductor", distribution=1, alpha=0.05,
       eta=0.2, k=3.0),
    _c("bsdf_furnace_ggx_alpha1e-4", "bsdf_furnace", 16384, bsdf="conductor", alpha=1e-4),
    _c("bsdf_furnace_dielectric_invisible", "bsdf_furnace", 16384, bsdf="dielectric", albedo=1.0),
    _c("bsdf_furnace_dielectric_ior1", "bsdf_furnace", 4096, bsdf="dielectric", albedo=1.0, eta=1.0),
    # the rough dielectric on a disk (a plane: reflection and refraction each leave after one event), from both
    # sides; on a sphere only at η = 1, where it is the invisible pass-through
    _c("bsdf_furnace_rough_dielectric_disk", "bsdf_furnace", 8192, bsdf="rough_dielectric", albedo=1.0,
       geometry="disk", alpha=0.3, eta=1.5, probes=12),
    _c("bsdf_furnace_rough_dielectric_disk_bsdf_only", "bsdf_furnace", 8192, bsdf="rough_dielectric", albedo=1.0,
       geometry="disk", alpha=0.3, eta=1.5, probes=12, nee=False),
    _c("bsdf_furnace_rough_dielectric_ior1", "bsdf_furnace", 4096, bsdf="rough_dielectric", albedo=1.0, eta=1.0),
    # Kulla–Conty: F ≡ 1 (n = k = 0) is flat to the table bound; a tinted gold-like one has the F_avg term
    _c("bsdf_furnace_compensated_white", "bsdf_furnace", 8192, bsdf="compensated_conductor", albedo=1.0,
       alpha=1.0, eta=0.0, k=0.0),
    _c("bsdf_furnace_compensated_tinted", "bsdf_furnace", 8192, bsdf="compensated_conductor", albedo=0.9,
       alpha=0.6, eta=0.2, k=3.0),
    _c("mirror_sphere", "mirror_sphere", 16384),
    _c("mirror_sphere_f64", "mirror_sphere", 16384, "f64"),
    _c("mirror_sphere_depth5", "mirror_sphere", 16384, max_depth=5),
    _c("mirror_sphere_grazing", "mirror_sphere", 32768, min_cos=0.005),
    # a tiny, intense emitter: radiance 1e6 over a solid angle of 1e-6 sr, found by NEE
    _c("ff_tiny_intense_nee", "form_factors", 16384, geometry="disk", nee=True, L=1e6, a=5.6419e-4, h=1.0),
    # spectral (XYZ on all three channels): a reflectance step, lines down to 1 nm at the range's ends, the
    # ColorChecker in D65
    _c("spectral_step", "spectral_sphere", 1024),
    _c("spectral_step_f64", "spectral_sphere", 1024, "f64"),
    _c("spectral_step_D65_depth2", "spectral_sphere", 2048, emission="D65", max_depth=2, width=8,
       height=8),
    _c("narrowband_3nm", "narrowband_sphere", 4096),
    _c("narrowband_1nm_at_360", "narrowband_sphere", 4096, center=360.5, width_nm=1.0),
    _c("narrowband_1nm_at_830_f64", "narrowband_sphere", 4096, "f64", center=829.5, width_nm=1.0),
    # time: motion blur (the trapezoid profile, resolved row by row), very fast motion (320 pixels per shutter),
    # a zero-length shutter, a turned box whose motion ended before the shutter opened, L_e(t) in a moving
    # interior sphere with NEE
    _c("moving_box", "moving_box", 2048),
    _c("moving_box_f64", "moving_box", 2048, "f64"),
    _c("moving_box_fast", "moving_box", 2048, D=20.0, a=-10.5, b=-10.2),
    _c("moving_box_zero_shutter", "moving_box", 2048, t0=0.37, t1=0.37),
    _c("moving_box_ended_turn", "moving_box", 2048, k0=-2.0, k1=-1.0, theta=90.0, D=0.3),
    _c("moving_box_mesh", "moving_box", 2048, shape="mesh"),
    _c("time_emission", "time_emission", 512),
    _c("time_emission_f64", "time_emission", 512, "f64"),
] + [_c(f"colorchecker_{i:02d}", "colorchecker_furnace", 1024, patch=i) for i in range(24)] + [
    # distinct colour channels, judged on R, G and B: the only checks that compile the RGB kernel (every other
    # RGB check is grey and carries one real, -DGREY). Per channel L_c = L_e,c(1 − ρ_c^{k+1})/(1 − ρ_c). With
    # NEE and unbounded roulette, whose q = min(1, max_c β_c) follows the blue channel while β_R falls as
    # (1/3)^k; then BSDF sampling alone, truncated at 4 events, the channels reversed, in fp64. (Appended, so
    # the checks above keep their seeds.)
    _c("sphere_rgb_nee_rr", "interior_sphere", 1024, rho=(0.3, 0.6, 0.9), Le=(1.0, 0.5, 0.25), nee=True,
       width=32, height=32),
    _c("sphere_rgb_depth4_f64", "interior_sphere", 1024, "f64", rho=(0.9, 0.6, 0.3), Le=(0.25, 0.5, 1.0),
       max_depth=4, width=32, height=32),
    # a still convex mesh in the furnace, a bipyramid whose outline carries triangle edges of every kind: a
    # triangle too large pokes past the outline (more coverage), one too small or shifted opens a crack into the
    # dark inside. At one event without roulette every hit returns exactly ρ L_env, so only the outline's pixels
    # are noisy; then unbounded with roulette and NEE; then depth 0 in fp64 (L_env(1 − c)). (Appended, so the
    # checks above keep their seeds.)
    _c("mesh_furnace_depth1", "mesh_furnace", 256, max_depth=1, rr="off"),
    _c("mesh_furnace_nee", "mesh_furnace", 256, nee=True),
    _c("mesh_furnace_depth0_f64", "mesh_furnace", 64, "f64", max_depth=0),
]

FULL_SCALE = 8  # --full: eight times the samples of every quick check, plus the stiffer albedos
FULL_EXTRA = [
    _c("sphere_rho0.999_stiff", "interior_sphere", 64, rho=0.999, width=16, height=16),
    _c("sphere_rho0.9999_stiff", "interior_sphere", 16, rho=0.9999, width=16, height=16),
    # a moving, time-modulated emissive mesh enclosure with NEE (the mesh path is ~20x slower than the sphere)
    _c("time_emission_mesh", "time_emission", 1024, shape="mesh", width=8),
]


@dataclass
class Result:
    check: Check
    expected_mean: float
    measured_mean: float
    stderr: float
    z: float
    p_value: float
    level: float
    min_detectable_bias: float
    pixel_tests: int
    pixel_failures: int
    worst_pixel_z: float
    nan_count: int
    inf_count: int
    seconds: float
    build_options: list = field(default_factory=list)
    samples_per_second: float = 0.0
    vertices_per_sample: float = 0.0
    channels: list = field(default_factory=list)   # per judged channel: name, expected, measured, z, p
    extra: dict = field(default_factory=dict)      # delta_e, delta_e_bound (colorchecker)
    tail: dict | None = None         # tail index of the samples (fredholm.tails), where the renderer counts them
    calibration: dict | None = None  # this check's variance-calibration term (fredholm.calibration)

    @property
    def verdict(self) -> str:
        """What was measured: ``non-finite`` (NaN or Inf samples), ``heavy-tailed`` (tail index below
        tails.HEAVY_TAIL_INDEX: the σ of every test is not to be trusted, whatever z says), ``biased`` (the
        whole-image test, a per-pixel test or the ΔE bound rejects) or ``no bias detected`` (with
        min_detectable_bias, the smallest relative bias the run would have caught with probability 0.9)."""
        if self.nan_count or self.inf_count or not math.isfinite(self.measured_mean):
            return "non-finite"
        if tails.heavy(self.tail):
            return "heavy-tailed"
        ok_de = self.extra.get("delta_e", 0.0) <= self.extra.get("delta_e_bound", math.inf)
        if self.p_value < self.level or self.pixel_failures or not ok_de:
            return "biased"
        return "no bias detected"

    @property
    def passed(self) -> bool:
        return self.verdict == "no bias detected"

    def as_dict(self) -> dict:
        c = self.check
        return {"name": c.label, "case": c.case, "parameters": c.params, "precision": c.precision, "spp": c.spp,
                "passed": self.passed, "expected_mean": self.expected_mean, "measured_mean": self.measured_mean,
                "stderr": self.stderr, "z": self.z, "p_value": self.p_value, "level": self.level,
                "min_detectable_bias": self.min_detectable_bias, "pixel_tests": self.pixel_tests,
                "pixel_failures": self.pixel_failures, "worst_pixel_z": self.worst_pixel_z,
                "nan_count": self.nan_count, "inf_count": self.inf_count, "seconds": self.seconds,
                "build_options": self.build_options, "samples_per_second": self.samples_per_second,
                "vertices_per_sample": self.vertices_per_sample, "channels": self.channels, "verdict": self.verdict,
                "tail": self.tail, "calibration": self.calibration, **self.extra}


def judged_channels(case: str, params: dict | None = None) -> tuple[int, ...]:
    """The image channels `judge` tests: those a case's ``channels(**params)`` names (R, G and B for a colour
    setting of the interior sphere), else its CHANNELS (X, Y, Z for the spectral cases), else G alone (a grey
    case: its three channels carry the same samples)."""
    return analytic_cases.get(case).channels(**(params or {}))


def tests_per_check(check: Check) -> int:
    """Whole-image and per-pixel test per judged channel (`judge`): 2 for a grey check, 6 for a spectral or an
    RGB one. Every run that splits a budget over checks (the gate, `compare`, the pytest plugin) counts them so."""
    return tests_per_case(check.case, check.params)


def tests_per_case(case: str, params: dict | None = None) -> int:
    return 2 * len(judged_channels(case, params))


def judge(check: Check, moments, level: float, seconds: float, build_options=(), sps=0.0, vps=0.0,
          per_pixel: bool | None = None, tail=None, halves=None, expected=None, dof=None) -> Result:
    """Judge a render against the case's closed form: channel G for the grey cases (their channels carry the
    same samples), X, Y and Z for the spectral ones, R, G and B for a colour check (`judged_channels`); the
    reported figures are the worst channel's.
    ``per_pixel`` = False overrides the case: the whole-image test then takes its standard error from the
    between-pixel spread of the residuals and no per-pixel tests are run (for renderers that give no variance).
    ``tail`` is the renderer's sample-magnitude histogram (RenderResult.tail), judged by fredholm.tails;
    ``halves`` = (moments of [0, n/2), moments of [n/2, n)) gives the check's variance-calibration term by
    independent halves, else, where the renderer gives its own variances, the term is the residual spread
    (fredholm.calibration); the run pools the terms into one test. ``expected`` replaces the case's closed form
    by another model's (an outside renderer's own definition, e.g. Mitsuba's rough conductor), same shape.
    ``dof`` gives the degrees of freedom of each pixel's variance where it is estimated from few values
    (fredholm/replicas.py: R − 1): each test's z is then referred to Student t with the Welch–Satterthwaite
    degrees of freedom of its pooled variance (`satterthwaite`) instead of the normal."""
    case = analytic_cases.get(check.case)
    if per_pixel is None:
        per_pixel = case.per_pixel
    exp = case.expected(**check.params) if expected is None else np.asarray(expected, np.float64)
    chans = judged_channels(check.case, check.params)
    names = ("X", "Y", "Z") if case.spectral else ("R", "G", "B")
    per = [_judge_channel(check, exp[..., c], moments, c, level, per_pixel,
                          None if dof is None else np.broadcast_to(dof, moments.mean.shape)[..., c]) for c in chans]
    w = min(per, key=lambda r: r["p"])
    extra = {}
    if case.delta_e is not None:
        extra = case.delta_e(moments, z_critical(level), **check.params)
    cc = chans[len(chans) // 2]   # one channel (G or Y): a pixel's channels share its paths
    if halves is not None:
        cal = calibration.halves(*halves, cc)
    elif per_pixel:
        cal = calibration.residuals(moments.mean, moments.variance_of_mean, exp, cc, ROUNDING[check.precision])
    else:
        cal = None
    if cal is not None:
        cal["check"] = check.label
    return Result(check, w["E"], w["M"], w["sigma"], w["z"], w["p"], level, max(r["mdb"] for r in per),
                  sum(r["tests"] for r in per), sum(r["fails"] for r in per), max(r["worst"] for r in per),
                  max(r["nan"] for r in per), max(r["inf"] for r in per), seconds, list(build_options), sps, vps,
                  [{"channel": names[c], **{k: r[k] for k in ("E", "M", "sigma", "z", "p")}}
                   for c, r in zip(chans, per)] if len(chans) > 1 else [], extra,
                  tails.tail_index(tail) if tail is not None else None, cal)


def _judge_channel(check: Check, e, moments, c: int, level: float, per_pixel: bool, dof=None) -> dict:
    m = moments.mean[..., c]
    v = moments.variance_of_mean[..., c]
    n = moments.n[..., c]
    rnd = ROUNDING[check.precision]
    npix = m.size
    nan, inf = int(moments.nan[..., c].sum()), int(moments.inf[..., c].sum())
    E = float(e.mean())
    M = float(m.mean())
    if per_pixel:
        se = float(np.sqrt(v.sum()) / npix)
    else:
        se = float((m - e).std(ddof=1) / np.sqrt(npix))  # between-probe spread of the residuals
    sigma = float(np.hypot(se, rnd * abs(E)))
    nu = None
    if dof is not None and per_pixel:
        nu = float(satterthwaite(v, dof, (rnd * abs(E) * npix) ** 2))
    elif dof is not None:
        nu = float(npix - 1)   # the between-pixel spread
    z, p = z_test(M, E, sigma, nu)
    mdb = min_detectable_bias(sigma, E, level)
    tests = fails = 0
    worst = 0.0
    if per_pixel and npix > 1:
        spp = int(n.max()) if n.size else 0
        g = max(1, math.ceil(MIN_TILE_SAMPLES / max(spp, 1)))
        k = npix // g
        if k >= 2:
            flat = lambda a: a.ravel()[: k * g].reshape(k, g)  # noqa: E731
            dm = flat(m).sum(1) - flat(e).sum(1)
            sd = np.hypot(np.sqrt(flat(v).sum(1)), rnd * np.abs(flat(e)).sum(1))
            with np.errstate(divide="ignore", invalid="ignore"):
                zt = np.where(sd > 0, dm / sd, np.where(dm == 0, 0.0, np.inf))
            nut = None if dof is None else satterthwaite(flat(v), flat(dof), (rnd * np.abs(flat(e)).sum(1)) ** 2, 1)
            tests, fails = k, holm_sidak(p_values(zt, nut), level)
            worst = float(np.max(np.abs(zt)))
    return {"E": E, "M": M, "sigma": sigma, "z": float(z), "p": p, "mdb": float(mdb), "tests": tests,
            "fails": fails, "worst": worst, "nan": nan, "inf": inf}


def convergence(seed: int, device=None, mutant=None, counts=(16, 64, 256, 1024)) -> dict:
    """Slope of log RMSE against log N for the interior sphere (ρ = 0.7, NEE), independent seeds per N."""
    from analytic_cases import interior_sphere
    from reference_renderer.render import render

    sc = interior_sphere.scene(rho=0.7, nee=True, width=32, height=32)
    e = interior_sphere.expected_value(0.7, 1.0, -1)
    rmse = []
    t0 = time.perf_counter()
    for i, n in enumerate(counts):
        r = render(sc, n, seed=(seed * 1000003 + 17 * i + 5) % 2 ** 32, device=device, mutant=mutant)
        rmse.append(float(np.sqrt(np.mean((r.moments.mean[..., 1] - e) ** 2))))
    slope = float(np.polyfit(np.log(counts), np.log(rmse), 1)[0])
    return {"name": "convergence_slope", "counts": list(counts), "rmse": rmse, "slope": slope,
            "passed": bool(-0.6 <= slope <= -0.4), "seconds": time.perf_counter() - t0}


def plan(mode: str = "quick", cases: list[str] | None = None) -> list[Check]:
    checks = list(QUICK)
    if mode == "full":
        checks = [Check(c.label, c.case, c.params, c.precision, c.spp * FULL_SCALE) for c in checks] + FULL_EXTRA
    if cases:
        unknown = [c for c in cases if c not in analytic_cases.CASES]
        if unknown:
            raise InputError("CASES", f"unknown case {unknown[0]!r}",
                             "use one of " + ", ".join(analytic_cases.CASES))
        checks = [c for c in checks if c.case in cases]
    return checks


def run(seed: int = 1, alpha: float = 1e-3, device=None, mutant: str | None = None, mode: str = "quick",
        cases: list[str] | None = None, with_convergence: bool = True, progress=None,
        stop_on_fail: bool = False, cluster=None) -> dict:
    """Run the plan. ``stop_on_fail`` ends the run at the first failed check (the verdict is already FAIL);
    the mutant tests use it, since they ask only whether the gate fails. ``cluster`` (a fredholm.cluster.Session)
    renders the checks there, all queued at once and judged in plan order: the same bits, verdicts and figures
    (the convergence check and the RGB-vs-spectral rows, small, render here)."""
    from reference_renderer.render import render

    checks = plan(mode, cases)
    conv = with_convergence and (not cases or "interior_sphere" in cases)
    # the Šidák split: the checks' tests, the variance calibration, the convergence check
    level = sidak_level(alpha, sum(tests_per_check(c) for c in checks) + 1 + (1 if conv else 0))
    results = []
    dev_info = {}
    t0 = time.perf_counter()
    jobs = []
    for i, c in enumerate(checks):
        scene = analytic_cases.get(c.case).scene(**c.params)
        # two independent halves of the sample range, merged exactly: the halves calibrate the variances
        sd, h = (seed * 7919 + 104729 * i) % 2 ** 32, c.spp // 2
        kw = dict(seed=sd, precision=c.precision, device=device, mutant=mutant)
        halves = ((0, h), (h, c.spp))
        if cluster is None:
            jobs.append((scene, lambda scene=scene, kw=kw, halves=halves: [render(scene, samples=s, **kw)
                                                                           for s in halves]))
        else:
            ps = [cluster.submit(scene, samples=s, label=c.label, **kw) for s in halves]
            jobs.append((scene, lambda ps=ps: [p.result() for p in ps], ps))
    try:
        for c, (scene, job, *_) in zip(checks, jobs):
            t = time.perf_counter()
            ra, rb = job()
            if ra.interrupted or rb.interrupted:   # Ctrl-C: no verdict on part of a check, no report
                raise KeyboardInterrupt
            dev_info = ra.device
            npix = scene.width * scene.height
            # on a cluster, the seconds the workers rendered (the wall clock also counts the queue)
            secs = sum(r.stats["cluster"]["worker_seconds"] if "cluster" in r.stats else r.render_seconds
                       for r in (ra, rb))
            results.append(judge(c, ra.moments.merge(rb.moments), level, time.perf_counter() - t, ra.build.options,
                                 npix * c.spp / secs if secs > 0 else math.inf,
                                 (ra.vertices + rb.vertices) / (npix * c.spp),
                                 tail=ra.tail + rb.tail, halves=(ra.moments, rb.moments)))
            if progress:
                progress(results[-1])
            if stop_on_fail and not results[-1].passed:
                break
    finally:   # stopped early, failed or interrupted: nothing left running on the cluster
        for _, _, *ps in jobs[len(results):]:
            for p in (ps[0] if ps else ()):
                p.cancel()
    rows = [x.as_dict() for x in results]
    cal = calibration.pooled([x.calibration for x in results], level)
    out = {"alpha": alpha, "mode": mode, "level_per_test": level, "seed": seed, "cases": rows,
           "variance_calibration": cal, "device": dev_info, "mutant": mutant}
    passed = all(x.passed for x in results) and cal["passed"]
    if conv and not (stop_on_fail and not passed):
        cv = convergence(seed, device, mutant)
        out["convergence"] = cv
        passed = passed and cv["passed"]
    if any(c.case == "spectral_sphere" for c in checks):
        out["rgb_vs_spectral"] = rgb_vs_spectral(seed, device, mutant)
    out["passed"] = passed
    out["seconds"] = time.perf_counter() - t0
    return out


def rgb_vs_spectral(seed: int, device=None, mutant=None, spp: int = 256) -> list[dict]:
    """Report rows (not pass/fail): the step-albedo sphere (ρ = 0.9 below 550 nm, 0.1 above; emission E and D65)
    rendered with an RGB film (spectra reduced to linear sRGB, the RGB result turned back to XYZ) and with the
    spectral film, beside the per-λ closed form: relative Y differences and the xy chromaticities."""
    from analytic_cases import spectral_sphere as ss
    from reference_renderer.render import render
    from reference_renderer.spectra import xyz_to_srgb_matrix

    rows = []
    for k, em in enumerate(("E", "D65")):
        exact = ss.expected_xyz(emission=em)
        got = {}
        for j, film in enumerate(("rgb", "spectral")):
            r = render(ss.scene(emission=em, film=film, width=8, height=8), spp,
                       seed=(seed * 31 + 7 * k + j) % 2 ** 32, device=device, mutant=mutant)
            mean = r.moments.image_mean()[0][:3]
            got[film] = np.linalg.solve(xyz_to_srgb_matrix(), mean) if film == "rgb" else mean
        xy = lambda v: (v[:2] / v.sum()).tolist()  # noqa: E731
        rows.append({"scene": f"spectral_sphere step, emission {em}", "Y_exact": float(exact[1]),
                     "Y_spectral": float(got["spectral"][1]), "Y_rgb": float(got["rgb"][1]),
                     "rel_Y_rgb": float(got["rgb"][1] / exact[1] - 1),
                     "rel_Y_spectral": float(got["spectral"][1] / exact[1] - 1),
                     "xy_exact": xy(exact), "xy_spectral": xy(got["spectral"]), "xy_rgb": xy(got["rgb"])})
    return rows


def _tail_text(t: dict) -> str:
    a = (t.get("tail") or {}).get("alpha")
    return "–" if a is None else ("∞" if a == math.inf else f"{a:.2f} ± {t['tail']['alpha_se']:.2f}")


def calibration_short(c: dict) -> str:
    """The console's line (fits a CI log's 120 columns): ratio, tiles, z, p, verdict."""
    if not c.get("dof"):
        return "variance calibration: no informative tiles"
    stat = "S/K" if c.get("method") == "halves" else "ratio R"
    return (f"variance calibration: {stat} {c['ratio']:.4f} over {c['dof']} tiles (1 when calibrated), "
            f"z {c['z']:+.2f}, p {c['p_value']:.2g}: {'pass' if c['passed'] else 'FAIL (variances miscalibrated)'}")


def markdown(rep: dict) -> str:
    lines = ["# fredholm check", "",
             f"Mode {rep['mode']}; family-wise false-alarm budget α = {rep['alpha']:g} over "
             f"{sum(2 * max(1, len(t.get('channels', []))) for t in rep['cases']) + ('convergence' in rep) + ('variance_calibration' in rep)} tests (Šidák level {rep['level_per_test']:.2g} "
             f"each). Device: {rep['device'].get('platform', '?')} / {rep['device'].get('device', '?')}.", "",
             "| check | prec | spp | expected | measured | z | p | min detectable bias (90 %) | pixel tests "
             "(fail) | max pixel \\|z\\| | NaN | Inf | vertices/sample | s | tail index | verdict |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for t in rep["cases"]:
        lines.append(
            f"| {t['name']} | {t['precision']} | {t['spp']} | {t['expected_mean']:.6g} | {t['measured_mean']:.6g} | "
            f"{t['z']:+.2f} | {t['p_value']:.3g} | {100 * t['min_detectable_bias']:.3f} % | {t['pixel_tests']} "
            f"({t['pixel_failures']}) | {t['worst_pixel_z']:.2f} | {t['nan_count']} | {t['inf_count']} | "
            f"{t['vertices_per_sample']:.2f} | {t['seconds']:.2f} | {_tail_text(t)} | "
            f"{t['verdict'] if t['passed'] else '**' + t['verdict'] + '**'} |")
    de = [t for t in rep["cases"] if "delta_e" in t]
    if de:
        lines += ["", "ColorChecker in D65 against colour-science (ΔE2000 of the fully covered pixels; bound = "
                  "noise at the test's z + the fixed ASTM-E308-vs-exact gap):", "",
                  "| check | ΔE2000 | bound | of which method gap | verdict |", "|---|---|---|---|---|"]
        lines += [f"| {t['name']} | {t['delta_e']:.4f} | {t['delta_e_bound']:.4f} | {t['delta_e_method_gap']:.4f} | "
                  f"{'pass' if t['delta_e'] <= t['delta_e_bound'] else '**FAIL**'} |" for t in de]
    if rep.get("rgb_vs_spectral"):
        lines += ["", "RGB against spectral rendering of the same scene (report, not a check):", "",
                  "| scene | Y exact | Y spectral (rel) | Y RGB (rel) | xy exact | xy spectral | xy RGB |",
                  "|---|---|---|---|---|---|---|"]
        f2 = lambda v: f"({v[0]:.4f}, {v[1]:.4f})"  # noqa: E731
        lines += [f"| {r['scene']} | {r['Y_exact']:.4f} | {r['Y_spectral']:.4f} ({100 * r['rel_Y_spectral']:+.2f} %) | "
                  f"{r['Y_rgb']:.4f} ({100 * r['rel_Y_rgb']:+.2f} %) | {f2(r['xy_exact'])} | {f2(r['xy_spectral'])} | "
                  f"{f2(r['xy_rgb'])} |" for r in rep["rgb_vs_spectral"]]
    if "variance_calibration" in rep:
        lines += ["", calibration.describe(rep["variance_calibration"], of="check")]
    if "convergence" in rep:
        c = rep["convergence"]
        lines += ["", f"Convergence: log RMSE against log N over N = {c['counts']}: slope {c['slope']:+.3f} "
                  f"(expected −0.5, pass in [−0.6, −0.4]): {'pass' if c['passed'] else '**FAIL**'}."]
    if rep.get("cluster"):
        lines += ["", f"Rendered on a Dask cluster: {cluster.describe(rep['cluster'])}."]
    lines += ["", f"Verdict: **{'PASS' if rep['passed'] else 'FAIL'}** in {rep['seconds']:.1f} s.", ""]
    return "\n".join(lines)


def console(rep: dict) -> str:
    """The summary a CI log shows: a fixed-width table of the checks (no markdown), the failing BRDF properties,
    and the verdict. The full tables are in check.md."""
    head = ("check", "prec", "spp", "z", "p", "bias90", "px fail", "NaN/Inf", "s", "verdict")
    rows = [(t["name"], t["precision"], str(t["spp"]), f"{t['z']:+.2f}", f"{t['p_value']:.2g}",
             f"{100 * t['min_detectable_bias']:.2g}%", f"{t['pixel_failures']}/{t['pixel_tests']}",
             f"{t['nan_count']}/{t['inf_count']}", f"{t['seconds']:.1f}", "pass" if t["passed"] else "FAIL " + t["verdict"])
            for t in rep["cases"]]
    w = [max(len(r[i]) for r in [head] + rows) for i in range(len(head))]
    fmt = lambda r: "  ".join(c.ljust(w[i]) if i == 0 else c.rjust(w[i]) for i, c in enumerate(r))  # noqa: E731
    dev = rep.get("device") or {}
    lines = [f"fredholm check: {rep['mode']}, seed {rep['seed']}, family-wise alpha "
             f"{rep.get('alpha_run', rep['alpha']):g}, Sidak level {rep['level_per_test']:.2g} per test",
             f"device: {dev.get('platform', '?')} / {dev.get('device', '?')}"]
    if rep.get("cluster"):
        lines.append(f"cluster: {cluster.describe(rep['cluster'])}")
    lines += ["bias90: the smallest relative bias each check detects with probability 0.9", fmt(head),
              fmt(tuple("-" * x for x in w))] + [fmt(r) for r in rows]
    if "variance_calibration" in rep:
        lines.append(calibration_short(rep["variance_calibration"]))
    if "convergence" in rep:
        c = rep["convergence"]
        lines.append(f"convergence slope {c['slope']:+.3f} (pass in [-0.6, -0.4]): {'pass' if c['passed'] else 'FAIL'}")
    if "brdfs" in rep:
        b = rep["brdfs"]
        res = b["results"]
        bad = [(i, r) for i, r in zip(result_ids(res), res) if not r["passed"]]
        lines.append(f"BRDF property suite: {len(res)} properties, {len(bad)} failed, {b['seconds']:.1f} s")
        for (model, prop), r in bad:
            lines.append(f"  FAIL {model}::{prop}: statistic {r['statistic']:.4g}, p {r['p_value']}, {r['worst']}")
    n_fail = sum(not t["passed"] for t in rep["cases"])
    tail = ""
    if "brdfs" in rep:
        tail = f"; {len(rep['brdfs']['results'])} BRDF properties, " \
               f"{sum(not r['passed'] for r in rep['brdfs']['results'])} failed"
    lines.append(f"verdict: {'PASS' if rep['passed'] else 'FAIL'} ({len(rep['cases'])} checks, {n_fail} failed{tail})")
    return "\n".join(lines)


def junit(rep: dict) -> str:
    suite = ET.Element("testsuite", name="fredholm.check", tests=str(len(rep["cases"]) + ("convergence" in rep)),
                       failures=str(sum(not t["passed"] for t in rep["cases"])
                                    + (0 if rep.get("convergence", {"passed": True})["passed"] else 1)),
                       time=f"{rep['seconds'] + rep.get('brdfs', {}).get('seconds', 0.0):.3f}")
    props = ET.SubElement(suite, "properties")
    dev = rep.get("device") or {}
    for k, v in (("mode", rep["mode"]), ("seed", rep["seed"]), ("alpha", rep.get("alpha_run", rep["alpha"])),
                 ("device", f"{dev.get('platform', '?')} / {dev.get('device', '?')}")):
        ET.SubElement(props, "property", name=k, value=str(v))
    for t in rep["cases"]:
        tc = ET.SubElement(suite, "testcase", classname=f"fredholm.{t['case']}", name=t["name"],
                           time=f"{t['seconds']:.3f}")
        if not t["passed"]:
            f = ET.SubElement(tc, "failure", message=f"{t['verdict']}: z = {t['z']:+.2f}, p = {t['p_value']:.3g}, "
                              f"pixel failures {t['pixel_failures']}, NaN {t['nan_count']}, Inf {t['inf_count']}")
            f.text = json.dumps(t, indent=1)
    if "variance_calibration" in rep:
        c = rep["variance_calibration"]
        tc = ET.SubElement(suite, "testcase", classname="fredholm.statistics", name="variance_calibration",
                           time="0.000")   # computed from the checks' renders: no time of its own
        if not c["passed"]:
            ET.SubElement(tc, "failure", message=calibration.describe(c, of="check"))
    if "convergence" in rep:
        c = rep["convergence"]
        tc = ET.SubElement(suite, "testcase", classname="fredholm.interior_sphere", name="convergence_slope",
                           time=f"{c['seconds']:.3f}")
        if not c["passed"]:
            ET.SubElement(tc, "failure", message=f"slope {c['slope']:+.3f}")
    rows = rep.get("brdfs", {}).get("results", [])
    for r, (model, prop) in zip(rows, result_ids(rows)):
        # the name is the pytest plugin's test id of the same property: MODEL[params]::PROPERTY[qualifier]
        tc = ET.SubElement(suite, "testcase", classname=f"fredholm.brdfs.{r['brdf']}", name=f"{model}::{prop}")
        if not r["passed"]:
            ET.SubElement(tc, "failure", message=f"statistic {r['statistic']:.4g}, p {r['p_value']}, {r['worst']}")
    n = len(suite.findall("testcase"))
    suite.set("tests", str(n))
    suite.set("failures", str(len(suite.findall("testcase/failure"))))
    return ET.tostring(suite, encoding="unicode")


def check_run_args(args) -> Path:
    """The options every statistical run shares (--alpha, --seed, --out); returns the output directory."""
    if not 0 < args.alpha < 1:
        raise InputError("--alpha", f"{args.alpha} is outside (0, 1)", "give a false-alarm budget such as 1e-3")
    if not 0 <= args.seed < 2 ** 32:
        raise InputError("--seed", f"{args.seed} is outside [0, 2^32)", "give a non-negative 32-bit seed")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError("--out", f"{out} is a file", "give a directory")
    return out


def main(args) -> int:
    out = check_run_args(args)
    for opt in ("json", "junit"):
        v = getattr(args, opt, None)
        # the directory must exist, or be the --out directory, which the run creates
        if v and not Path(v).resolve().parent.is_dir() and Path(v).resolve().parent != out.resolve():
            raise InputError(f"--{opt}", f"directory of {v!r} does not exist", "create it or choose another path")
    mode = "full" if args.full else "quick"
    plan(mode, args.cases)  # validates the case names before rendering anything
    with_brdfs = not args.no_brdfs and not args.cases
    # one family-wise budget for the run: α/2 (Šidák) for the analytic cases and for the BRDF suite each
    a_half = sidak_level(args.alpha, 2) if with_brdfs else args.alpha
    session = cluster.session_of(args, progress=sys.stderr.isatty())
    try:
        rep = run(args.seed, a_half, args.device, mode=mode, cases=args.cases or None, cluster=session)
        if session is not None:
            rep["cluster"] = {**session.capacity.as_dict(), "wall_seconds": rep["seconds"]}
    finally:
        if session is not None:
            session.close()
    rep["alpha_run"] = args.alpha
    md = markdown(rep)
    if with_brdfs:
        from . import brdf_suite   # OpenCL, only when the BRDF suite runs

        brep = brdf_suite.run(quick=(mode == "quick"), seed=args.seed, alpha=a_half, plots=out / "brdf_plots")
        rep["brdfs"] = {k: brep[k] for k in ("passed", "alpha", "seconds", "results", "plots")}
        rep["passed"] = rep["passed"] and brep["passed"]
        md += "\n## BRDF property suite\n\n" + brdf_suite.table(brep) + "\n"
        md += f"\nOverall verdict (cases and BRDFs, family-wise α = {args.alpha:g}): " \
              f"**{'PASS' if rep['passed'] else 'FAIL'}**\n"

    from reference_renderer.files import write_atomic as write

    write(out / "check.json", json.dumps(rep, indent=2))
    write(out / "check.md", md)
    if args.json:
        write(Path(args.json), json.dumps(rep, indent=2))
    if args.junit:
        write(Path(args.junit), junit(rep))
    print(console(rep))
    print(f"report: {out / 'check.md'}, {out / 'check.json'}" + (f", JUnit: {args.junit}" if args.junit else ""))
    return 0 if rep["passed"] else 1
