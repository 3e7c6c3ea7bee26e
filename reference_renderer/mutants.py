"""The tracer's mutant catalogue: planted bugs, each a small textual change of one kernel file.

A statistical check earns its place by failing on these. `render(..., mutant=NAME)` builds the program with the
change applied (the change must match exactly once, so a refactor that removes the target line is caught).

A mutant with ``twin`` (model, old, new) changes the model's float64 twin as well, the same error made in both
(`twin_planted`: the registry serves a copy of the twin built from its changed source): every expected value
taken from the twin moves with the kernel, so only an oracle outside the model (brdfs/oracles) can see it.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass

from . import bsdfs


@dataclass(frozen=True)
class Mutant:
    name: str
    file: str
    old: str
    new: str
    doc: str
    cases: tuple[str, ...] = ()  # the gate cases that compile and exercise the change (spectral- or
                                 # time-only code), or the only ones whose scenes can show it; () = all
    twin: tuple[str, str, str] | None = None   # (model, old, new): the same change in the model's twin


# the gate cases that compile spectral code (spectrum.cl, film.cl)
SPECTRAL_CASES = ("spectral_sphere", "narrowband_sphere", "colorchecker_furnace")
# the gate's one case with checks of distinct colour channels, the only ones that compile the RGB branches of
# real.cl, hit.cl and render.cl (every other RGB check is grey and compiles -DGREY)
RGB_CASES = ("interior_sphere",)

CATALOGUE = [
    Mutant("albedo_1pct_high", "lambert.cl", "s.weight = (s.pdf > 0) ? b->albedo : spec_fill(0);",
           "s.weight = (s.pdf > 0) ? mul(b->albedo, (real)1.01) : spec_fill(0);", "BSDF weight 1 % too large"),
    Mutant("rr_no_reweight", "integrator.cl", "beta = mul(ps->beta, 1 / q);", "beta = mul(ps->beta, (real)1);", "roulette survivors not reweighted"),
    Mutant("emission_skipped_at_depth1", "integrator.cl", "ps->L = add(ps->L, mul(mul(ps->beta, w), Le));",
           "if (ps->depth != 1) ps->L = add(ps->L, mul(mul(ps->beta, w), Le));", "emission lost after the first bounce"),
    Mutant("mis_weight_one", "integrator.cl", "real w = power_heuristic(pdf_l, bsdf_pdf(&b, wil, wo));",
           "real w = 1;", "NEE counted with weight 1 beside weighted BSDF hits (double counting)"),
    Mutant("emission_double_counted", "integrator.cl", """                    w = power_heuristic(ps->pdf_prev, emitter_pdf_solid_angle(sc, ps->hit.emitter, ps->hit.t,
                                                                              dot(ps->hit.n, ps->ray.d)));""",
           """                    w = 1;""", "BSDF-sampled emission at full weight beside weighted NEE"),
    Mutant("nee_missing_cosine", "integrator.cl", "ps->L = add(ps->L, mul(mul(mul(mul(ps->beta, f), fabs(wil.z)), Le), w / pdf_l));",
           "ps->L = add(ps->L, mul(mul(mul(ps->beta, f), Le), w / pdf_l));", "NEE contribution without |cos θ_i|"),
    Mutant("light_pdf_off_by_constant", "emitters.cl", "return sc->env_pdf_select * t * t / (emitter_rec(sc, e)[7] * fabs(cos_l));",
           "return (real)1.3 * sc->env_pdf_select * t * t / (emitter_rec(sc, e)[7] * fabs(cos_l));",
           "the MIS light pdf of BSDF hits 30 % too large"),
    Mutant("sphere_self_hit_epsilon", "shape_sphere.cl", "    if (ray->skip == id) {                     /* leaving this sphere: the other root, in closed form */",
           "    if (0) {", "spheres re-hit themselves: rays leave without the exact root, relying on t > 0 alone"),
    Mutant("light_pdf_missing_cos", "integrator.cl", "pdf_l = sc->env_pdf_select * a.pdf_area * dist * dist / fabs(cos_l);",
           "pdf_l = sc->env_pdf_select * a.pdf_area * dist * dist;", "area-to-solid-angle Jacobian without cos θ_l"),
    # the side test of NEE (emitters.cl's emitted_radiance: front side, or both when two-sided) given a normal
    # turned towards the shading point: every one-sided emitter lights points behind it by NEE, while BSDF hits on
    # its back still see none. A scene with no shading point behind a one-sided emitter renders bitwise as before:
    # only the form-factor rows with the emitter turned away put one there (E = 0 exactly on correct code), so the
    # gate runs those
    Mutant("nee_back_of_one_sided", "integrator.cl", "Le = emitted_radiance(sc, e, a.p, a.n, neg(wi));",
           "Le = emitted_radiance(sc, e, a.p, cos_l > 0 ? a.n : neg(a.n), neg(wi));",
           "NEE lights a shading point from the back of a one-sided emitter (its side test flipped there)",
           ("form_factors",)),
    Mutant("nan_weight", "lambert.cl", "s.flags = 0;",
           "s.flags = 0;\n    if (u.x < (real)0.01) s.weight = spec_fill(NAN);",
           "1 % of BSDF samples return a NaN weight"),
    Mutant("nan_pdf", "lambert.cl", "s.pdf = fabs(s.wi.z) * (real)INV_PI;",
           "s.pdf = (u.x < (real)0.01) ? (real)NAN : fabs(s.wi.z) * (real)INV_PI;",
           "1 % of BSDF samples return a NaN pdf (a path that ended there would hide it as a darker image)"),
    # the statistics' own foundation: the per-pixel variance the tests divide by (render.cl writes S2, the host
    # forms M2 = S2 − S1²/n); caught by the gate's variance calibration (fredholm/calibration.py)
    Mutant("variance_x2", "render.cl", "out_s2[NCH * j + c] = S2[a];",
           "out_s2[NCH * j + c] = 2 * S2[a] - S1[a] * S1[a] / max((acc_t)n[a], (acc_t)1);",
           "per-pixel M2 doubled: every test's σ √2 too large, its power silently lower"),
    Mutant("variance_x0.5", "render.cl", "out_s2[NCH * j + c] = S2[a];",
           "out_s2[NCH * j + c] = (S2[a] + S1[a] * S1[a] / max((acc_t)n[a], (acc_t)1)) / 2;",
           "per-pixel M2 halved: every z √2 too large"),
    # M2/n in the moments fold: each block's M2 = S2 − S1²/n (formed on the host) becomes M2 (n − 1)/n, as if
    # the block's s² were M2/n; the blocks' and launches' merges are untouched (at 16 spp the box's launches hold 4 samples,
    # so its variances read 0.79×). No mean moves, and the pooled calibration, dominated by many-sample checks
    # where n/(n − 1) ≈ 1, does not resolve it: the variance calibration's sample-count classes do
    Mutant("variance_m2_over_n", "render.cl", "out_s2[NCH * j + c] = S2[a];",
           "out_s2[NCH * j + c] = S2[a] - (S2[a] - S1[a] * S1[a] / max((acc_t)n[a], (acc_t)1)) "
           "/ max((acc_t)n[a], (acc_t)1);",
           "each launch's variance M2/n instead of M2/(n − 1): variances too small by up to (n − 1)/n",
           ("closed_box",)),
    # unbiased but heavy-tailed: survivors of q = min(0.95, max β) are reweighted by 1/q, so β grows as
    # (ρ/0.95)^k where ρ > 0.95 and the weight's tail index falls below 2 (infinite variance)
    Mutant("roulette_capped", "integrator.cl", "real q = fmin((real)1, spec_max(ps->beta));",
           "real q = fmin((real)0.95, spec_max(ps->beta));",
           "roulette survival capped at 0.95: unbiased, infinite variance where the albedo exceeds 0.95"),
    Mutant("depth_off_by_one", "integrator.cl", "if (ps->depth == max_depth) {",
           "if (ps->depth == max_depth + 1) {", "max_depth counts one event too many"),
    # RGB code (neither GREY nor SPECTRAL): a grey scene compiles one real per path, so only the gate's checks
    # with distinct channels (sphere_rgb_*) run it
    Mutant("colour_records_bgr", "hit.cl", "#define load_spec(sc, p) load3(p)",
           "#define load_spec(sc, p) v3((p)[2], (p)[1], (p)[0])",
           "colour records (albedo, radiance, intensity) read in B, G, R order", RGB_CASES),
    # spectral mode (kernels/spectrum.cl, film.cl): caught by the spectral checks of the gate
    Mutant("lambda_pdf_weight", "spectrum.cl", "*w = 1 / (HERO_COUNT * p);",
           "*w = (real)LAMBDA_RANGE / HERO_COUNT;",
           "wavelengths importance-sampled but weighted as if uniform (1/(4 · 1/470) instead of 1/(4 p(λ)))",
           SPECTRAL_CASES),
    Mutant("cmf_off_by_one", "film.cl", "__global const real* a = cmf + 3 * i;",
           "__global const real* a = cmf + 3 * (i + 1);", "CMF table read one 1-nm bin too far", SPECTRAL_CASES),
    Mutant("hero_not_rotated", "spectrum.cl", "wrap_unit(u + (real)0.25), wrap_unit(u + (real)0.5), wrap_unit(u + (real)0.75)",
           "u + (real)0.25, u + (real)0.5, u + (real)0.75",
           "hero offsets not wrapped into the range: wavelengths beyond 830 nm", SPECTRAL_CASES),
    # unbiased, less efficient: offsets j/3 put the last companion on the hero (u + 1 wraps to u), so only three
    # distinct wavelengths of four are stratified; no mean moves, the spectral checks' σ grows (efficiency check)
    Mutant("hero_offsets_thirds", "spectrum.cl",
           "wrap_unit(u + (real)0.25), wrap_unit(u + (real)0.5), wrap_unit(u + (real)0.75)",
           "wrap_unit(u + (real)1 / 3), wrap_unit(u + (real)2 / 3), wrap_unit(u + (real)1)",
           "hero offsets j/3 instead of j/4: the last companion equals the hero, the stratification lost",
           SPECTRAL_CASES),
    Mutant("rho_averaged_over_lambda", "spectrum.cl", """    return v4(spectrum_eval1(s, lam.x), spectrum_eval1(s, lam.y), spectrum_eval1(s, lam.z),
              spectrum_eval1(s, lam.w));""",
           """    return spec_fill((spectrum_eval1(s, lam.x) + spectrum_eval1(s, lam.y) + spectrum_eval1(s, lam.z)
                     + spectrum_eval1(s, lam.w)) / 4);""",
           "spectra (albedo) averaged over the path's wavelengths before use", SPECTRAL_CASES),
    # time (time.cl, motion.cl and the MOTION / EMIT_TIME parts of emitters.cl): only scenes with a time
    # dimension compile these lines, so the gate's time cases are the ones that can see them
    Mutant("shutter_over_2t1", "time.cl", "return tdata[0] + (tdata[1] - tdata[0]) * u;",
           "return tdata[0] + (2 * tdata[1] - tdata[0]) * u;", "sample times drawn over [t0, 2 t1]",
           ("moving_box", "time_emission")),
    Mutant("nee_time_frozen", "emitters.cl", "Pose ps = motion_at(sc->tdata + m, sc->time);",
           "Pose ps = motion_at(sc->tdata + m, sc->tdata[0]);",
           "NEE samples a moving emitter where it was when the shutter opened, not at the path's time",
           ("time_emission",)),
    Mutant("rotation_wrong_sign", "motion.cl", "p.T = load3(a + 1); p.q = load3(a + 4); p.w = a[7];",
           "p.T = load3(a + 1); p.q = neg(load3(a + 4)); p.w = a[7];", "keyframe rotations turn the wrong way",
           ("moving_box",)),
    Mutant("translation_not_interpolated", "motion.cl", "p.T = add(p.T, mul(s, sub(load3(b + 1), p.T)));", "",
           "the translation holds the previous key's value between keys", ("moving_box",)),
    Mutant("emission_phase_wrong", "time.cl", "sc->time / r[1] + r[2]", "sc->time / r[1] - r[2]",
           "L_e(t) with the phase of the wrong sign", ("time_emission",)),
    # BSDF code as the tracer renders it (brdfs/*.cl is assembled into the tracer): the gate's furnace rows of
    # the rough dielectric and of the compensated conductor must see what the BRDF suite sees
    Mutant("rough_dielectric_missing_eta2", "rough_dielectric.cl", "return mul(b->albedo, v / (e * e));",
           "return mul(b->albedo, v);", "refraction without the radiance scaling 1/e² (the importance BTDF)",
           ("bsdf_furnace",)),
    Mutant("compensation_wrong_Eavg", "compensated_conductor.cl",
           "    real mavg = b->p[4];\n    if (!(mavg > 0)) return f;",
           "    real mavg = b->p[4] * (real)1.05;\n    if (!(mavg > 0)) return f;",
           "the Kulla–Conty lobe normalised with an E_avg 5 % off", ("bsdf_furnace",)),
    # the same error in a kernel and in its twin (issue 27): σ taken as degrees by both, so the furnace's
    # expected value (from the twin) moves with the render; the gate's oracle check (brdfs/oracles) sees it
    Mutant("oren_nayar_sigma_degrees", "oren_nayar.cl", "real sigma = b->p[0];",
           "real sigma = b->p[0] * (real)(PI / 180);",
           "Oren–Nayar σ converted from degrees in the kernel and in its twin alike", ("bsdf_furnace",),
           twin=("oren_nayar", "    sigma = params[0]\n", "    sigma = params[0] * np.pi / 180\n")),
    # the ray–triangle test (shape_mesh.cl, still and moving meshes alike): the mesh furnace sees a triangle
    # that pokes past the solid's outline or opens a crack into its dark inside (the moving box's mesh row
    # sees them too)
    Mutant("tri_enlarged", "shape_mesh.cl", "if (v < 0 || u + v > 1) return false;",
           "if (v < 0 || u + v > (real)1.02) return false;", "triangles 2 % too large (u + v ≤ 1.02)",
           ("mesh_furnace",)),
    Mutant("tri_shrunk", "shape_mesh.cl", "if (v < 0 || u + v > 1) return false;",
           "if (v < 0 || u + v > (real)0.98) return false;", "triangles 2 % too small (u + v ≤ 0.98)",
           ("mesh_furnace",)),
    Mutant("tri_shifted", "shape_mesh.cl", "real u = dot(tv, pv) * inv;", "real u = dot(tv, pv) * inv - (real)0.01;",
           "triangles shifted in their planes by 1 % of their first edge", ("mesh_furnace",)),
    Mutant("tri_vertex_offset", "shape_mesh.cl", "real3 v0 = load3(tr), e1 = load3(tr + 3), e2 = load3(tr + 6);",
           "real3 v0 = mul(load3(tr), (real)1.01), e1 = load3(tr + 3), e2 = load3(tr + 6);",
           "each triangle moved by 1 % of its first vertex's position (the solid opens at its edges)",
           ("mesh_furnace",)),
]


BY_NAME = {m.name: m for m in CATALOGUE}


def apply(file_name: str, text: str, mutant: str | None) -> str:
    if mutant is None:
        return text
    m = BY_NAME[mutant]
    if m.file != file_name:
        return text
    if text.count(m.old) != 1:
        raise RuntimeError(f"mutant {m.name}: target not found exactly once in {m.file}")
    return text.replace(m.old, m.new)


@contextmanager
def twin_planted(mutant: str | None):
    """The mutant's change applied to its model's twin for the duration (nothing for a mutant without ``twin``):
    the registry (reference_renderer.bsdfs) serves the changed twin to pack, the cases and the oracle check."""
    m = BY_NAME[mutant] if mutant is not None else None
    if m is None or m.twin is None:
        yield
        return
    model, old, new = m.twin

    def change(text: str) -> str:
        if text.count(old) != 1:
            raise RuntimeError(f"mutant {m.name}: target not found exactly once in the twin of {model}")
        return text.replace(old, new)

    with bsdfs.twin_replaced(model, change):
        yield
