"""The gate's plan: the checks of `fredholm check`, each a case at one setting, precision and sample count,
keyed by its label, and the seed each check renders with.

A check's seed is a function of the run's seed and the check's label alone (`check_seed`), not of its place
in the plan: a row inserted anywhere, or a selection of rows (`fredholm check CASES`, the pytest plugin's
--fredholm-cases), renders every other check with the samples it has in the whole plan.

The plan follows the registries: `plan` adds a row at the defaults (`derived`) for every case
(analytic_cases.CASES) that no row of QUICK renders, and a bsdf_furnace row for every registered BSDF model
(reference_renderer.bsdfs) that no bsdf_furnace row of QUICK names, so that a new case or model is in the gate
the moment it is registered; the rows written here choose the settings and sample counts a case or model needs.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import analytic_cases
from reference_renderer import bsdfs
from reference_renderer.errors import InputError


@dataclass(frozen=True)
class Check:
    label: str
    case: str
    params: dict
    precision: str
    spp: int


def check_seed(seed: int, label: str, series: int = 0) -> int:
    """The 32-bit seed of the check ``label`` in a run of seed ``seed``: the first four bytes (little-endian)
    of SHA-256("seed/label/series"). ``series`` numbers further renders of the same row (compare's sample
    counts). A cryptographic hash, not an arithmetic formula, so the seeds of distinct labels share no
    structure, and it is the same on every platform and Python version (unlike hash())."""
    d = hashlib.sha256(f"{seed}/{label}/{series}".encode()).digest()
    return int.from_bytes(d[:4], "little")


def _c(label, case, spp, precision="f32", **params):
    return Check(label, case, params, precision, spp)


QUICK = [
    _c("sphere_rho0.5_rr", "interior_sphere", 4096, rho=0.5, width=64, height=64),
    _c("sphere_rho0.5_rr_f64", "interior_sphere", 4096, "f64", rho=0.5, width=64, height=64),
    _c("sphere_rho0.8_nee", "interior_sphere", 1024, rho=0.8, nee=True, width=64, height=64),
    _c("sphere_rho0.8_nee_f64", "interior_sphere", 1024, "f64", rho=0.8, nee=True, width=64, height=64),
    _c("sphere_rho0.7_depth3_nee", "interior_sphere", 256, rho=0.7, max_depth=3, rr="off", nee=True, width=32,
       height=32),
    _c("sphere_rho0.99_stiff", "interior_sphere", 512, rho=0.99, width=32, height=32),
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
    # emitters from both sides, each with two probes looking at the emitter from either side: a one-sided emitter
    # turned away from the receiver (E = 0 and its back reads 0, exactly: the exact test of a zero closed form),
    # with NEE in fp32 and fp64 and by BSDF sampling alone; a two-sided one (E = πLF whichever way it faces, L on
    # both sides). Each shares its program with the form-factor row of its geometry, precision and NEE below; they
    # come first, so that a run stopped at the first failure (the mutant tests) stops at them
    _c("ff_disk_away_nee", "form_factors", 4096, geometry="disk", facing="away", emitter_probes=True),
    _c("ff_perpendicular_away_nee_f64", "form_factors", 4096, "f64", geometry="perpendicular_rect", facing="away",
       emitter_probes=True),
    _c("ff_parallel_away_bsdf", "form_factors", 4096, geometry="parallel_rect", facing="away", emitter_probes=True,
       nee=False),
    _c("ff_disk_two_sided_away_nee", "form_factors", 65536, geometry="disk", facing="away", two_sided=True,
       emitter_probes=True),
    _c("ff_perpendicular_two_sided_bsdf", "form_factors", 65536, geometry="perpendicular_rect", two_sided=True,
       emitter_probes=True, nee=False),
    _c("ff_perpendicular_two_sided_away_nee_f64", "form_factors", 65536, "f64", geometry="perpendicular_rect",
       facing="away", two_sided=True, emitter_probes=True),
    _c("ff_disk_nee", "form_factors", 262144, geometry="disk", nee=True),
    _c("ff_disk_bsdf", "form_factors", 2097152, geometry="disk", nee=False),
    _c("ff_parallel_nee", "form_factors", 262144, geometry="parallel_rect", nee=True),
    _c("ff_parallel_bsdf", "form_factors", 4194304, geometry="parallel_rect", nee=False),
    _c("ff_perpendicular_nee", "form_factors", 262144, "f64", geometry="perpendicular_rect", nee=True),
    _c("ff_perpendicular_bsdf", "form_factors", 4194304, geometry="perpendicular_rect", nee=False),
    _c("bsdf_furnace_lambert", "bsdf_furnace", 16384, bsdf="lambert"),
    _c("bsdf_furnace_oren_nayar", "bsdf_furnace", 16384, bsdf="oren_nayar"),
    _c("bsdf_furnace_phong", "bsdf_furnace", 16384, bsdf="phong"),
    _c("bsdf_furnace_phong_bsdf_only", "bsdf_furnace", 16384, bsdf="phong", nee=False),
    _c("bsdf_furnace_ggx", "bsdf_furnace", 65536, bsdf="conductor"),
    _c("bsdf_furnace_ggx_f64", "bsdf_furnace", 65536, "f64", bsdf="conductor"),
    _c("bsdf_furnace_beckmann_metal", "bsdf_furnace", 16384, bsdf="conductor", distribution=1, alpha=0.05,
       eta=0.2, k=3.0),
    _c("bsdf_furnace_ggx_alpha1e-4", "bsdf_furnace", 65536, bsdf="conductor", alpha=1e-4),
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
    _c("mirror_sphere", "mirror_sphere", 32768),
    _c("mirror_sphere_f64", "mirror_sphere", 32768, "f64"),
    _c("mirror_sphere_depth5", "mirror_sphere", 16384, max_depth=5),
    _c("mirror_sphere_grazing", "mirror_sphere", 163840, min_cos=0.005),
    # a tiny, intense emitter: radiance 1e6 over a solid angle of 1e-6 sr, found by NEE
    _c("ff_tiny_intense_nee", "form_factors", 16384, geometry="disk", nee=True, L=1e6, a=5.6419e-4, h=1.0),
    # spectral (XYZ on all three channels): a reflectance step, lines down to 1 nm at the range's ends, the
    # ColorChecker in D65
    _c("spectral_step", "spectral_sphere", 2048),
    _c("spectral_step_f64", "spectral_sphere", 2048, "f64"),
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
    _c("time_emission", "time_emission", 1024),
    _c("time_emission_f64", "time_emission", 1024, "f64"),
] + [_c(f"colorchecker_{i:02d}", "colorchecker_furnace", 1024, patch=i) for i in range(24)] + [
    # distinct colour channels, judged on R, G and B: the only checks that compile the RGB kernel (every other
    # RGB check is grey and carries one real, -DGREY). Per channel L_c = L_e,c(1 − ρ_c^{k+1})/(1 − ρ_c). With
    # NEE and unbounded roulette, whose q = min(1, max_c β_c) follows the blue channel while β_R falls as
    # (1/3)^k; then BSDF sampling alone, truncated at 4 events, the channels reversed, in fp64.
    _c("sphere_rgb_nee_rr", "interior_sphere", 1024, rho=(0.3, 0.6, 0.9), Le=(1.0, 0.5, 0.25), nee=True,
       width=32, height=32),
    _c("sphere_rgb_depth4_f64", "interior_sphere", 1024, "f64", rho=(0.9, 0.6, 0.3), Le=(0.25, 0.5, 1.0),
       max_depth=4, width=32, height=32),
    # a still convex mesh in the furnace, a bipyramid whose outline carries triangle edges of every kind: a
    # triangle too large pokes past the outline (more coverage), one too small or shifted opens a crack into the
    # dark inside. At one event without roulette every hit returns exactly ρ L_env, so only the outline's pixels
    # are noisy; then unbounded with roulette and NEE; then depth 0 in fp64 (L_env(1 − c)).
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


DERIVED_SPP = 4096          # a derived case row: the case at its defaults
DERIVED_BSDF_SPP = 65536    # a derived bsdf_furnace row: probes, so cheap per sample (as the rows above)


def derived(rows: list[Check]) -> list[Check]:
    """The rows the registries add to ``rows``: ``<case>`` at its defaults for each case no row renders, and
    ``bsdf_furnace_<model>`` for each registered model no bsdf_furnace row names (on the disk, lossless, for a
    model whose twin declares TRANSMISSIVE; the sphere otherwise), in registry order."""
    cases = {c.case for c in rows}
    furnace = analytic_cases.get("bsdf_furnace")
    default = furnace.PARAMETERS["bsdf"].default
    models = {c.params.get("bsdf", default) for c in rows if c.case == "bsdf_furnace"}
    out = [_c(name, name, DERIVED_SPP) for name in analytic_cases.CASES if name not in cases]
    for m in bsdfs.models():
        if m.name not in models:
            disk = {"geometry": "disk", "albedo": 1.0} if furnace.module.transmissive(m.name) else {}
            out.append(_c(f"bsdf_furnace_{m.name}", "bsdf_furnace", DERIVED_BSDF_SPP, bsdf=m.name, **disk))
    return out


def plan(mode: str = "quick", cases: list[str] | None = None) -> list[Check]:
    """The checks of a run: QUICK and the rows the registries add to it (`derived`), or with mode "full" each at
    FULL_SCALE times its samples plus FULL_EXTRA; only those of ``cases`` (case names) when given."""
    checks = list(QUICK) + derived(QUICK)
    if mode == "full":
        checks = [Check(c.label, c.case, c.params, c.precision, c.spp * FULL_SCALE) for c in checks] + FULL_EXTRA
    if cases:
        unknown = [c for c in cases if c not in analytic_cases.CASES]
        if unknown:
            raise InputError("CASES", f"unknown case {unknown[0]!r}",
                             "use one of " + ", ".join(analytic_cases.CASES))
        checks = [c for c in checks if c.case in cases]
    return _unique(checks)


def _unique(checks: list[Check]) -> list[Check]:
    seen = set()
    for c in checks:
        if c.label in seen:   # a label is a check's identity: its seed, its test id, its report row
            raise ValueError(f"check label {c.label!r} appears twice in the gate's plan")
        seen.add(c.label)
    return checks


_unique(QUICK + FULL_EXTRA)
