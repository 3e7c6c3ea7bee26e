r"""`fredholm diagnose ROW --renderer SPEC`: localise a finding with controls that tell its causes apart.

A row that reads biased says that the renderer's mean differs from the case's closed form, not where. A
*control* is a transformation of the row — of the case's parameters, of the renderer's settings, of the samples,
or of how the render is compared — under which the row is judged again, each against the case's own closed form
for what it renders (one runner: fredholm/runner.py), and the verdicts of the controls side by side localise the
cause. The controls (`CONTROLS`, in table order):

| control | what changes | its closed form |
|---|---|---|
| `row` | nothing: the row as given | the row's |
| `depth1` | max_depth = 1: direct light alone | the case's at max_depth 1 |
| `depthK` | max_depth = K (`--depth`, 16), roulette as the row has it | the case's truncated closed form at K |
| `rr_off` | max_depth = K, Russian roulette off | the same truncated closed form |
| `nee_off` | light sampling (next-event estimation) off: BSDF sampling alone | the row's (NEE changes no expectation) |
| `mis_off` | light sampling without MIS (where the renderer allows it) | the row's |
| `sampler` | another sampler or sampling pattern | the row's |
| `spp` | a quarter of the samples | the row's |
| `resolution` | another image width (and height), 3/2 of the row's | the case's at that resolution |
| `scale` | the case's scale (or radius) times 1/100 | the case's at that scale |
| `placement` | the row's render against the closed form moved by −1, 0, +1 rows and columns | the case's, moved |
| `subpixel` | the camera shifted by a fraction of a pixel | none: no case's closed form takes a camera offset |
| `f64` | double precision | the row's |

The parameter controls (`depth1`, `depthK`, `rr_off`, `resolution`, `scale`) need the case to have the
parameter (max_depth; width; scale or radius); the renderer controls (`rr_off`, `nee_off`, `mis_off`, `sampler`,
`f64`) are what an adapter declares it can express: `Adapter.control(name)` returns the adapter that renders the
control (the reference tracer's `:rroff`, Cycles' `light_sampling=forward` …) or raises NotTranslatable with the
reason, which the table prints as ``not available (reason)``. A control that equals the row (`depthK` on a row
already at depth K) is left out.

The sentence each control supports (`sentence`) follows one decision table (docs/cli.md, "fredholm diagnose"):
a control that reads *no bias detected* where the row reads biased (or heavy-tailed) removes the cause — "it
disappears without roulette", "… without light sampling", "… with another sampler", "… in fp64"; one that stays
biased keeps it; `depth1` biased says "the bias is in direct lighting", `depth1` without bias that it needs two
or more scattering events; `spp`, `resolution` and `scale` compare the two biases (their difference against its
standard error at the run's level: a bias that moves with the sample count is a 1/N start-up effect, such as a
fixed first sample; one that moves with the scale a length that does not scale, such as a ray offset);
`placement` names the whole-pixel shift under which the render agrees with the closed form. A row biased with
roulette and not without it is *heavy-tailed or a roulette defect* (docs/statistics.md, "Heavy tails"), with the
tail index: the row's own sample histogram where the renderer counts one (the reference tracer), else that of its
replica means (`replica_tail`).

Every judged control's tests share one family-wise budget α (Šidák over the controls' tests).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field

import numpy as np

import analytic_cases
from reference_renderer.errors import InputError
from reference_renderer.moments import Moments

from . import adapters, replicas, runner, tails
from .adapters.base import NotTranslatable, Request
from .compare import PROBE_SERIES, SERIES, STANDARD, STIFF, base_of, label_of, model_of
from .gate import Check, check_seed, tests_per_case
from .gate.judging import judge
from .options import parse_sets
from .stats import sidak_level, z_test

DEPTH = 16             # the truncated depth K of the roulette controls, where the row is unbounded
SCALE = 0.01          # the scale control's factor on the case's scale (or radius)
TAIL_REPLICAS = 64     # replicas whose means give the tail index where a renderer counts no histogram


@dataclass(frozen=True)
class Control:
    name: str
    what: str      # the table's control cell
    kind: str      # row | params | renderer | samples | judge | none


CONTROLS = (
    Control("row", "the row as given", "row"),
    Control("depth1", "max_depth 1 (direct light)", "params"),
    Control("depthK", "max_depth K with roulette", "params"),
    Control("rr_off", "max_depth K, roulette off", "renderer"),
    Control("nee_off", "light sampling (NEE) off", "renderer"),
    Control("mis_off", "light sampling without MIS", "renderer"),
    Control("sampler", "another sampler or pattern", "renderer"),
    Control("spp", "a quarter of the samples", "samples"),
    Control("resolution", "another resolution (3/2 the width)", "params"),
    Control("scale", "the scene scaled by 1/100", "params"),
    Control("placement", "closed form moved by whole pixels", "judge"),
    Control("subpixel", "camera shifted by a fraction of a pixel", "none"),
    Control("f64", "double precision", "renderer"),
)
BY_NAME = {c.name: c for c in CONTROLS}
RENDERER_CONTROLS = tuple(c.name for c in CONTROLS if c.kind == "renderer")
FINDING = ("biased", "heavy-tailed", "non-finite")


@dataclass
class Line:
    """One control's line of the table."""

    control: str
    what: str
    verdict: str = ""            # the judge's verdict, or not available / not translatable / failed
    reason: str = ""
    rel_bias: float | None = None
    stderr: float | None = None
    z: float | None = None
    p_value: float | None = None
    min_detectable_bias: float | None = None
    spp: int | None = None
    params: dict = field(default_factory=dict)
    renderer: str = ""
    sentence: str = ""
    extra: dict = field(default_factory=dict)   # placement: the shift; rr_off: the tail index
    tail: dict | None = None
    seconds: float | None = None

    @property
    def judged(self) -> bool:
        return self.verdict in ("biased", "heavy-tailed", "non-finite", "no bias detected")

    def as_dict(self) -> dict:
        return {"control": self.control, "what": self.what, "verdict": self.verdict, "reason": self.reason or None,
                "rel_bias": self.rel_bias, "stderr": self.stderr, "z": self.z, "p_value": self.p_value,
                "min_detectable_bias": self.min_detectable_bias, "spp": self.spp, "parameters": self.params,
                "renderer": self.renderer, "sentence": self.sentence, "tail": self.tail, **self.extra,
                "seconds": self.seconds}


# -- the row ---------------------------------------------------------------------------------------------------

def resolve_row(row: str, sets: list[str] | None) -> tuple[str, dict, str]:
    """(case, parameters, label) of ROW: a case name (at its compare base, with `--set KEY=VALUE` over it) or the
    label of one of compare's standard or stiff rows."""
    extra = dict(parse_sets(sets))
    if row in analytic_cases.CASES:
        params = {**base_of(row), **extra}
    else:
        known = {r.label: r for r in [*STANDARD, *STIFF]}
        if row not in known:
            raise InputError("ROW", f"{row!r} is neither a case nor a compare row label",
                             "give a case (fredholm cases) or a row label such as interior_sphere_rho0.9")
        r = known[row]
        row, params = r.case, {**r.params, **extra}
    try:
        analytic_cases.get(row).params(**params)
    except InputError as exc:
        raise InputError(f"--set {exc.field}", exc.problem, exc.fix) from None
    return row, params, label_of(row, params)


def default_spp(case: str) -> int:
    """compare's largest count for the case: a camera row's SERIES, a probe row's PROBE_SERIES."""
    return (SERIES if base_of(case) else PROBE_SERIES)[-1]


# -- the controls as rows ----------------------------------------------------------------------------------------

def _has(case: str, name: str) -> bool:
    return name in analytic_cases.get(case).PARAMETERS


def control_row(name: str, case: str, params: dict, spp: int, depth: int) -> tuple[dict, int] | str:
    """(parameters, samples) of a parameter or sample control, or why it does not apply to the case."""
    p = dict(params)
    if name in ("depth1", "depthK", "rr_off"):
        if not _has(case, "max_depth"):
            return f"{case} has no max_depth parameter"
        k = 1 if name == "depth1" else (p["max_depth"] if p.get("max_depth", -1) >= 0 else depth)
        if name == "depthK" and p.get("max_depth", -1) >= 0:
            return "the row is already at a finite depth"
        p["max_depth"] = k
        return p, spp
    if name == "spp":
        return p, max(2, spp // 4)
    if name == "resolution":
        if not _has(case, "width"):
            return f"{case} has no width parameter (probes, or a fixed image)"
        w = int(analytic_cases.get(case).params(**p)["width"])
        p["width"] = w + max(1, w // 2)
        if _has(case, "height"):
            h = int(analytic_cases.get(case).params(**p)["height"])
            p["height"] = h + max(1, h // 2)
        return p, spp
    if name == "scale":
        key = next((k for k in ("scale", "radius") if _has(case, k)), None)
        if key is None:
            return f"{case} has no scale or radius parameter"
        p[key] = float(analytic_cases.get(case).params(**p)[key]) * SCALE
        return p, spp
    return p, spp


def _line_of(ctrl: Control, out: runner.Outcome, params: dict, renderer: str) -> Line:
    line = Line(ctrl.name, ctrl.what, params=params, renderer=renderer)
    if out.status != "ok":
        line.verdict = "not available" if out.status == "skipped" else out.status
        line.reason = out.reason
        return line
    g = out.result
    line.verdict = g.verdict
    _figures(line, g)
    line.spp = out.check.spp
    line.tail = g.tail
    line.seconds = sum(p["render_seconds"] or 0.0 for p in out.points)
    return line


def _figures(line: Line, g) -> None:
    E, M = g.expected_mean, g.measured_mean
    line.rel_bias = (M - E) / E if E else M - E
    line.stderr = g.stderr / abs(E) if E else g.stderr
    line.z, line.p_value, line.min_detectable_bias = g.z, g.p_value, g.min_detectable_bias
    line.extra.update(pixel_tests=g.pixel_tests, pixel_failures=g.pixel_failures, level=g.level)


def _run(ad, name: str, case: str, params: dict, spp: int, precision: str, seed: int, level: float,
         label: str) -> runner.Outcome:
    check = Check(f"{label}~{name}", case, params, precision, spp)
    return runner.run(ad, check, seed, level, runner.Options(counts=(spp,), model=model_of))


# -- placement: the render against the closed form moved by whole pixels ----------------------------------------

SHIFTS = tuple((dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1))


def _crop(m: Moments) -> Moments:
    s = (slice(1, -1), slice(1, -1))
    return Moments(m.n[s], m.mean[s], m.m2[s], m.nan[s], m.inf[s])


def placement(out: runner.Outcome, expected: np.ndarray, level: float) -> tuple[dict, object, object]:
    """The whole-pixel shift (dy, dx) that best fits: the render's interior (one pixel in from each edge)
    against the closed form moved dy rows down and dx columns right (rendered[y, x] against expected[y − dy,
    x − dx]), by the sum of squared z over the pixels of the judged channel; the judge at (0, 0) and at the best
    shift. A render that agrees only under a shift (dy, dx) ≠ (0, 0) is placed that far off."""
    r = out.rendered
    m = _crop(r.moments)
    c = analytic_cases.get(out.check.case).channels(**out.check.params)
    c = c[len(c) // 2]
    H, W = expected.shape[:2]
    var = m.variance_of_mean[..., c]
    chi = {}
    for dy, dx in SHIFTS:
        e = expected[1 - dy:H - 1 - dy, 1 - dx:W - 1 - dx]
        d = m.mean[..., c] - e[..., c]
        s2 = var + (1e-7 * np.abs(e[..., c])) ** 2
        with np.errstate(divide="ignore", invalid="ignore"):
            chi[(dy, dx)] = float(np.nansum(d * d / s2)) if r.has_variance else float(np.sum(d * d))
    best = min(SHIFTS, key=lambda s: (chi[s], abs(s[0]) + abs(s[1])))

    def judged(s):
        dy, dx = s
        e = expected[1 - dy:H - 1 - dy, 1 - dx:W - 1 - dx]
        return judge(out.check, m, level, 0.0, per_pixel=None if r.has_variance else False, expected=e,
                     dof=None if r.dof is None else _crop_array(r.dof))

    return {"shift": list(best), "chi2": {f"{dy},{dx}": v for (dy, dx), v in chi.items()}}, judged((0, 0)), \
        judged(best)


def _crop_array(a):
    return np.asarray(a)[1:-1, 1:-1]


def shift_words(dy: int, dx: int) -> str:
    parts = []
    if dy:
        parts.append(f"one pixel row {'low' if dy > 0 else 'high'}")
    if dx:
        parts.append(f"one pixel column {'right' if dx > 0 else 'left'}")
    return " and ".join(parts)


# -- the tail index of replica means ------------------------------------------------------------------------------

TAIL_OFFSET = 64   # bins below 2^0 of the normalised deviations


def replica_tail(ad, case: str, params: dict, spp: int, seed: int, label: str, R: int = TAIL_REPLICAS) -> dict:
    """The tail index of a row's replica means, for a renderer that counts no sample histogram: R independent
    renders of ⌈spp/R⌉ samples (fredholm/replicas.py's seeds), per pixel of the judged channel the deviations
    |m_r − median| / MAD of its R means (a robust per-pixel scale, so that pixels pool), binned by power of two
    and given to fredholm.tails.tail_index. A mean of n samples whose survival function has index α < 2 has a
    centred tail of the same index (the generalised central limit theorem: stable laws of index α), so the
    estimate reads the samples' α; a light tail (normal means) leaves the deviations within a few MADs and the
    estimate large (docs/statistics.md, "Heavy tails")."""
    k = replicas.per_replica(spp, R)
    seeds = [replicas.replica_seed(check_seed(seed, f"{label}~tail"), r) for r in range(R)]
    req = Request(case, dict(params), f"{label}~tail", k, None, seeds[0], "f32", {})
    adapters.prepare(ad, req)
    outs = ad.render_replicas(req, k, seeds)
    c = analytic_cases.get(case).channels(**params)
    c = c[len(c) // 2]
    m = np.stack([np.asarray(o.moments.mean, np.float64)[..., c] for o in outs])   # (R, H, W)
    med = np.median(m, 0)
    mad = np.median(np.abs(m - med), 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.abs(m - med) / mad
    d = d[:, np.isfinite(mad) & (mad > 0)].ravel()
    d = d[np.isfinite(d)]
    hist = np.zeros(2 * TAIL_OFFSET + 2, np.int64)
    pos = d[d > 0]
    bins = np.clip(1 + np.floor(np.log2(pos)).astype(np.int64) + TAIL_OFFSET, 1, hist.size - 1)
    np.add.at(hist, bins, 1)
    hist[0] = int((d == 0).sum())
    t = tails.tail_index(hist)
    t.update(source=f"{R} replica means of {k} spp", replicas=R)
    return t


def tail_text(t: dict | None) -> str:
    if not t or t.get("alpha") is None:
        return "tail index not estimable (too few tail samples)"
    a = t["alpha"]
    src = t.get("source", "the samples' magnitude histogram")
    if math.isinf(a):
        return f"tail index ∞ ({src}: every tail sample in one bin)"
    return f"tail index {a:.2f} ± {t['alpha_se']:.2f} ({src})"


# -- the decision table -------------------------------------------------------------------------------------------

def _pct(x: float) -> str:
    return f"{100 * x:+.3f} %"


def _differ(a: Line, b: Line, level: float) -> tuple[bool, float]:
    """Do two lines' relative biases differ (their difference against its standard error, at `level`)?"""
    s = math.hypot(a.stderr or 0.0, b.stderr or 0.0)
    z, p = z_test(a.rel_bias, b.rel_bias, s) if s > 0 else (0.0, 1.0)
    return p < level, float(z)


def sentence(line: Line, row: Line, lines: dict, level: float) -> str:
    """The sentence a control's verdict supports, given the row's (the decision table of docs/cli.md)."""
    v, name = line.verdict, line.control
    if not line.judged:
        return ""
    if name == "row":
        t = line.extra.get("tail_index")
        return {"biased": "the finding to localise", "heavy-tailed": "the finding to localise (heavy-tailed)",
                "non-finite": "the finding to localise (non-finite samples)"}.get(
            v, "the row reads no bias detected: nothing to localise") + (f"; {tail_text(t)}" if t else "")
    found = row.verdict in FINDING
    bad = v in FINDING
    if name == "depth1":
        return ("the bias is in direct lighting" if bad else
                "direct lighting agrees: the bias needs two or more scattering events" if found else
                "direct lighting agrees")
    if name == "depthK":
        k = line.params.get("max_depth")
        return (f"biased at depth {k} too: not only in paths longer than {k}" if bad else
                f"depth {k} with roulette agrees: the bias is in paths longer than {k}, or in the roulette's tail"
                if found else f"depth {k} agrees")
    if name == "rr_off":
        with_rr = lines.get("depthK")
        rr_bad = found or (with_rr is not None and with_rr.verdict in FINDING)
        if bad:
            return "it stays without roulette: not the roulette"
        if rr_bad:
            t = line.extra.get("tail_index")
            heavy = ("; heavy-tailed: " if tails.heavy(t) else "; ") + tail_text(t) if t else ""
            return "it disappears without roulette: heavy-tailed or a roulette defect" + heavy
        return "roulette off agrees"
    if name == "placement":
        dy, dx = line.extra.get("shift", [0, 0])
        if (dy, dx) != (0, 0) and not bad and line.extra.get("unshifted_verdict") in FINDING:
            return f"the image is {shift_words(dy, dx)}: it agrees with the closed form moved so"
        if (dy, dx) != (0, 0):
            return f"the closed form moved {dy:+d} rows, {dx:+d} columns fits best, and still reads {v}"
        return "no whole-pixel shift fits better: not image placement"
    if name in ("spp", "resolution", "scale"):
        differ, z = _differ(line, row, level)
        what = {"spp": "the sample count", "resolution": "the resolution", "scale": "the scene's scale"}[name]
        if differ:
            tail = {"spp": " (a 1/N start-up effect, such as a fixed first sample)",
                    "resolution": " (an image-placement or pixel-footprint effect)",
                    "scale": " (a length that does not scale with the scene: a ray offset or epsilon)"}[name]
            return f"it changes with {what}: {_pct(line.rel_bias)} against {_pct(row.rel_bias)} (z = {z:+.1f}){tail}"
        return f"the same with {what} ({_pct(line.rel_bias)}, z = {z:+.1f} against the row)" if found else \
            f"{what} changes nothing"
    gone = {"nee_off": "it disappears without light sampling: the bias is in light sampling or its MIS weights",
            "mis_off": "it disappears without MIS: the bias is in the MIS weights",
            "sampler": "it disappears with another sampler: the bias is in the sampler or its pattern",
            "f64": "it disappears in fp64: a precision effect"}
    stays = {"nee_off": "it stays without light sampling: not light sampling alone",
             "mis_off": "it stays without MIS: not the MIS weights",
             "sampler": "it stays with another sampler: not the sampler",
             "f64": "it stays in fp64: not precision"}
    if found:
        return stays[name] if bad else gone[name]
    return f"biased under this control only: {line.what} brings a bias in" if bad else "agrees"


# -- the run ------------------------------------------------------------------------------------------------------

def diagnose(ad, case: str, params: dict, label: str, spp: int, seed: int = 1, alpha: float = 1e-3,
             depth: int = DEPTH, only: tuple[str, ...] | None = None, precision: str = "f32",
             progress=None) -> dict:
    """Every control of `only` (default: all) on the row, judged; the table's lines and the sentences."""
    t0 = time.perf_counter()
    names = ["row"] + [c.name for c in CONTROLS if c.name != "row" and (only is None or c.name in only)]
    # the judged controls' tests share α: each re-rendered control counts the case's tests, placement two more
    m = sum(tests_per_case(case, params) for n in names if BY_NAME[n].kind not in ("none",))
    level = sidak_level(alpha, max(m, 1))
    lines: dict[str, Line] = {}
    row_out = None
    for name in names:
        ctrl = BY_NAME[name]
        if progress:
            progress(name)
        if ctrl.kind == "none":
            lines[name] = Line(name, ctrl.what, "not available",
                               "no case's closed form takes a camera offset; `resolution` and `spp` test placement "
                               "and first-sample effects instead")
            continue
        if ctrl.kind == "judge":
            lines[name] = _placement_line(ctrl, row_out, ad, level)
            continue
        cr = control_row(name, case, params, spp, depth)
        if isinstance(cr, str):
            lines[name] = Line(name, ctrl.what, "not available", cr)
            continue
        p, n = cr
        cad = ad
        if ctrl.kind == "renderer":
            try:
                cad = ad.control(name)
            except NotTranslatable as exc:
                lines[name] = Line(name, ctrl.what, "not available", str(exc))
                continue
        prec = "f64" if name == "f64" else precision
        out = _run(cad, name, case, p, n, prec, seed, level, label)
        line = _line_of(ctrl, out, p, cad.name)
        if name == "row":
            row_out = out
        lines[name] = line
    row = lines["row"]
    rr = lines.get("rr_off")
    if row.verdict in FINDING and any(lines[n].judged for n in ("rr_off", "depthK") if n in lines):
        # the heavy-tail rule's tail index: the row's sample histogram, else its replica means
        row.extra["tail_index"] = row.tail if row.tail and row.tail.get("alpha") is not None else \
            _replica_tail_or_none(ad, case, params, spp, seed, label)
        if rr is not None:
            rr.extra["tail_index"] = row.extra["tail_index"]
    for line in lines.values():
        line.sentence = sentence(line, row, lines, level)
    return {"case": case, "parameters": params, "label": label, "renderer": ad.name, "spp": spp, "seed": seed,
            "alpha": alpha, "level_per_test": level, "depth": depth, "lines": [lines[n] for n in names],
            "seconds": time.perf_counter() - t0}


def _replica_tail_or_none(ad, case, params, spp, seed, label):
    try:
        return replica_tail(ad, case, params, spp, seed, label)
    except NotTranslatable:
        return None


def _placement_line(ctrl: Control, row_out, ad, level: float) -> Line:
    line = Line(ctrl.name, ctrl.what)
    if row_out is None or row_out.status != "ok":
        line.verdict, line.reason = "not available", "the row did not render"
        return line
    from reference_renderer.scene import Camera

    ck = row_out.check
    sc = analytic_cases.get(ck.case).scene(**ck.params)
    if not isinstance(sc.sensor, Camera) or sc.height < 3 or sc.width < 3:
        line.verdict, line.reason = "not available", "the row is not a camera image of at least 3 × 3 pixels"
        return line
    _, e, _ = model_of(ad, ck, row_out.rendered)
    info, g0, g = placement(row_out, e, level)
    line.verdict = g.verdict
    _figures(line, g)
    line.spp = ck.spp
    line.extra.update({"shift": info["shift"], "unshifted_verdict": g0.verdict,
                  "unshifted_rel_bias": (g0.measured_mean - g0.expected_mean) / g0.expected_mean
                  if g0.expected_mean else None})
    line.what = f"closed form moved {info['shift'][0]:+d} rows, {info['shift'][1]:+d} columns (interior)"
    return line


# -- output -----------------------------------------------------------------------------------------------------

def cell_bias(line: Line) -> str:
    if line.rel_bias is None:
        return ""
    return f"{_pct(line.rel_bias)} ± {100 * line.stderr:.3f} %"


def cell_verdict(line: Line) -> str:
    if line.verdict == "not available":
        return f"not available ({line.reason})"
    if line.verdict in ("not translatable", "failed"):
        return f"{line.verdict} ({line.reason})"
    x = line.extra
    if line.verdict == "biased" and line.p_value is not None and line.p_value >= x.get("level", 0.0) \
            and x.get("pixel_failures"):
        return f"biased locally ({x['pixel_failures']} of {x['pixel_tests']} tiles)"
    if line.verdict == "biased":
        return f"biased (z = {line.z:+.1f})"
    if line.verdict == "no bias detected" and line.min_detectable_bias is not None:
        return f"no bias detected (detects {100 * line.min_detectable_bias:.2g} %)"
    return line.verdict


def table(rep: dict) -> list[tuple[str, str, str, str]]:
    return [(f"{ln.control}: {ln.what}", cell_verdict(ln), cell_bias(ln), ln.sentence) for ln in rep["lines"]]


def console(rep: dict) -> str:
    rows = table(rep)
    w = [max(len(r[i]) for r in rows + [("control", "verdict", "bias ± s.e.", "")]) for i in range(3)]
    w = [min(x, cap) for x, cap in zip(w, (56, 36, 20))]
    out = [f"fredholm diagnose {rep['label']} on {rep['renderer']} ({rep['spp']} spp, seed {rep['seed']}, "
           f"level per test {rep['level_per_test']:.2g})"]
    out.append(f"{'control':{w[0]}}  {'verdict':{w[1]}}  {'bias ± s.e.':{w[2]}}  supports")
    for r in rows:
        out.append(f"{r[0]:{w[0]}}  {r[1]:{w[1]}}  {r[2]:{w[2]}}  {r[3]}")
    return "\n".join(out)


def markdown(rep: dict, command: str) -> str:
    def esc(s: str) -> str:
        return s.replace("|", "\\|")

    out = [f"# fredholm diagnose: {rep['label']} on {rep['renderer']}", "",
           f"`{command}` — {rep['spp']} spp, seed {rep['seed']}, α = {rep['alpha']:g} over the controls' tests "
           f"(level per test {rep['level_per_test']:.3g}), truncated depth K = {rep['depth']}.", "",
           "| control | verdict | bias ± s.e. | supports |", "|---|---|---|---|"]
    out += [f"| {' | '.join(esc(c) for c in r)} |" for r in table(rep)]
    return "\n".join(out) + "\n"


def as_json(rep: dict, command: str) -> str:
    d = {k: v for k, v in rep.items() if k != "lines"}
    d["command"] = command
    d["lines"] = [ln.as_dict() for ln in rep["lines"]]
    return json.dumps(d, indent=1, default=_json_default)


def _json_default(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def parse_controls(text: str | None) -> tuple[str, ...] | None:
    if not text:
        return None
    names = tuple(x.strip() for x in text.split(",") if x.strip())
    bad = [n for n in names if n not in BY_NAME or n == "row"]
    if bad or not names:
        raise InputError("--controls", f"unknown control {bad[0] if bad else text!r}",
                         "use a comma-separated subset of " + ",".join(c.name for c in CONTROLS if c.name != "row"))
    return names


def exit_code(rep: dict) -> int:
    """4 when the row did not render (failed, not available), 1 when it reads a finding, else 0."""
    row = rep["lines"][0]
    if row.verdict in ("failed", "not available"):
        return 4
    return 1 if row.verdict in FINDING else 0


def main(args) -> int:
    """`fredholm diagnose ROW --renderer SPEC` (docs/cli.md)."""
    import shlex
    import sys

    from reference_renderer.files import write_atomic

    from .gate import check_run_args

    from types import SimpleNamespace

    checked = check_run_args(SimpleNamespace(alpha=args.alpha, seed=args.seed, out=args.out or "."))
    out_dir = checked if args.out else None
    if "," in args.renderer:
        raise InputError("--renderer", "diagnose takes one renderer",
                         "give one spec, e.g. --renderer mitsuba:scalar_rgb")
    ad = adapters.get(args.renderer)
    case, params, label = resolve_row(args.row, args.set)
    spp = args.spp or default_spp(case)
    if spp < 2:
        raise InputError("--spp", f"{spp} is below 2", "give --spp 256 or more")
    if args.depth < 1:
        raise InputError("--depth", f"{args.depth} is below 1", "give --depth 16")
    only = parse_controls(args.controls)
    ok, why = ad.available()
    if not ok:
        print(f"fredholm: {ad.name} is not available here: {why}", file=sys.stderr)
        return 4

    def tick(name):   # progress: on a terminal only, as every subcommand's (docs/cli.md)
        if not args.quiet and sys.stderr.isatty():
            print(f"fredholm diagnose: {name}", file=sys.stderr)

    rep = diagnose(ad, case, params, label, spp, args.seed, args.alpha, args.depth, only, progress=tick)
    command = "fredholm " + " ".join(shlex.quote(a) for a in (args.argv or []))
    print(console(rep))
    if out_dir is not None:
        md, js = markdown(rep, command), as_json(rep, command)
        out_dir.mkdir(parents=True, exist_ok=True)
        write_atomic(out_dir / "diagnose.md", md)
        write_atomic(out_dir / "diagnose.json", js)
        print(f"diagnose: {out_dir / 'diagnose.md'}, {out_dir / 'diagnose.json'}")
    return exit_code(rep)
