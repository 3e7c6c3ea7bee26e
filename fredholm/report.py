"""The report builder of `fredholm report` and `fredholm compare`.

Writes into DIR (each file to a temporary name, then renamed):

- ``report.html`` — self-contained (PNG figures embedded as base64): the verdict table, the metrics table, the
  error-against-time plot and, per row, the rendered / expected / z-score images of each renderer;
- ``report.md`` — the same tables in Markdown, with the PNGs beside it;
- ``report.json`` — every number: per row and renderer each point of the series (spp, seed, render and build
  seconds, samples/s, NaN/Inf counts, every metric), the gate's test on the largest count, the verdict, the
  convergence slopes, the efficiency ratios; and the environment: the OpenCL device and driver (PoCL's
  version), package versions, Python, the precision and the build flags of every render;
- ``error_vs_time.png`` — RMSE against render seconds on log–log axes, one curve per renderer, one panel per
  row, shared axes within a panel, with a line of slope −½ through the reference's first point;
- per renderer, one line on its variance calibration (calibration.describe: the pooled residual-spread
  ratio, 1 when its per-pixel variances are right, the test and what a rejection means), in the Markdown and
  HTML reports and, with every figure of the test, under ``variance_calibration`` in report.json;
- ``images_<row>.png`` — per renderer: the rendered image, the expected image (both tone-mapped with one
  exposure: x/(x + m), m the expected image's mean, then the sRGB curve) and the per-pixel z-score
  (x − e)/σ (σ from the pixel's variance, or the between-pixel spread when none was given) on a diverging map
  clipped at ±4.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
import os
import platform
import sys
from pathlib import Path

import numpy as np

from reference_renderer.files import write_atomic

from . import cluster

PACKAGES = ("numpy", "scipy", "pyopencl", "pocl-binary-distribution", "OpenEXR", "trimesh", "colour-science",
            "scikit-image", "matplotlib", "flip-evaluator", "mitsuba", "drjit")


def environment(runs) -> dict:
    from importlib.metadata import PackageNotFoundError, version

    import fredholm

    vers = {}
    for p in PACKAGES:
        try:
            vers[p] = version(p)
        except PackageNotFoundError:
            vers[p] = None
    # the reference tracer's OpenCL device (a dict); an outside renderer names its own in words ("CPU")
    dev = next((r.info["device"] for r in runs if isinstance(r.info.get("device"), dict)), None)
    return {"fredholm": fredholm.__version__, "python": sys.version.split()[0], "platform": platform.platform(),
            "machine": platform.machine(), "cpu_count": os.cpu_count(), "device": dev,
            "pocl": (dev or {}).get("driver_version"), "packages": vers}


def _write(path: Path, data: bytes | str) -> None:
    write_atomic(path, data)


def _fig_png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=72)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return buf.getvalue()


def tonemap(x: np.ndarray, m: float) -> np.ndarray:
    """x/(x + m) then the sRGB transfer curve; m > 0 is the exposure key (the expected image's mean)."""
    x = np.where(np.isfinite(x), np.maximum(x, 0.0), 0.0)  # display only: non-finite pixels are counted elsewhere
    y = x / (x + m)
    return np.where(y <= 0.0031308, 12.92 * y, 1.055 * np.power(y, 1 / 2.4) - 0.055)


def z_image(r, e: np.ndarray) -> np.ndarray:
    m = r.moments.mean[..., 1]
    if r.has_variance:
        v = r.moments.variance_of_mean[..., 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(v > 0, (m - e[..., 1]) / np.sqrt(v), 0.0)
    d = m - e[..., 1]
    s = float(np.std(d, ddof=1)) if d.size > 1 else 0.0
    return d / s if s > 0 else np.zeros_like(d)


def plot_error_vs_time(rep: dict) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = rep["rows"]
    ncol = min(len(rows), 3)
    nrow = math.ceil(len(rows) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.6 * ncol, 2.9 * nrow), squeeze=False)
    for ax, label in zip(axes.ravel(), rows):
        first, span = None, []
        for r in rep["runs"]:
            if r.row.label != label or r.status != "ok":
                continue
            t = [p["render_seconds"] for p in r.points]
            e = [p["metrics"]["rmse"] for p in r.points]
            if any(x is None for x in t):
                t = [p["spp"] for p in r.points]
                ax.text(0.02, 0.02, f"{r.renderer}: no timings", transform=ax.transAxes, fontsize=6)
                continue
            ax.loglog(t, e, "o-", ms=3, label=r.renderer)
            span += t
            if first is None:
                first = (t[0], e[0])
        if first:
            tt = np.array([min(span), max(span)])
            ax.loglog(tt, first[1] * (tt / first[0]) ** -0.5, "k--", lw=0.8, label="slope −½")
        ax.set_title(label, fontsize=8)
        ax.set_xlabel("render seconds", fontsize=7)
        ax.set_ylabel("RMSE", fontsize=7)
        ax.tick_params(labelsize=6)
        ax.legend(fontsize=5)
    for ax in axes.ravel()[len(rows):]:
        ax.axis("off")
    fig.tight_layout()
    return _fig_png(fig)


def plot_images(rep: dict, label: str) -> bytes | None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import analytic_cases

    runs = [r for r in rep["runs"] if r.row.label == label and r.status == "ok" and r.last is not None]
    if not runs:
        return None
    row = runs[0].row
    e = analytic_cases.get(row.case).expected(**row.params)
    key = float(np.mean(e)) or 1.0
    h, w = e.shape[:2]
    aspect = "auto" if h < 4 else "equal"
    fig, axes = plt.subplots(len(runs), 3, figsize=(6.6, 2.0 * len(runs)), squeeze=False)
    for ax_row, r in zip(axes, runs):
        ax_row[0].imshow(tonemap(r.last.moments.mean[..., :3], key), aspect=aspect, interpolation="nearest")
        ax_row[0].set_title(f"{r.renderer}\n{r.points[-1]['spp']} spp", fontsize=7)
        ax_row[1].imshow(tonemap(e[..., :3], key), aspect=aspect, interpolation="nearest")
        ax_row[1].set_title("expected (closed form)", fontsize=7)
        im = ax_row[2].imshow(z_image(r.last, e), cmap="RdBu_r", vmin=-4, vmax=4, aspect=aspect, interpolation="nearest")
        ax_row[2].set_title("z-score (G)", fontsize=7)
        fig.colorbar(im, ax=ax_row[2], fraction=0.046)
        for a in ax_row:
            a.set_xticks([])
            a.set_yticks([])
    fig.tight_layout()
    return _fig_png(fig)


def _fmt(x, spec=".4g"):
    if x is None:
        return "–"
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    return format(x, spec)


def _pct(x, spec=".3f") -> str:
    return "–" if x is None or not math.isfinite(x) else f"{100 * x:{spec}} %"


COLOURS = {"biased": "#f3b4b4", "no bias detected": "#c9e7c4", "heavy-tailed": "#ffdca8", "non-finite": "#dcc0ea",
           "not translatable": "#e4e4e4", "failed": "#bdbdbd"}


def cell(r) -> str:
    """One matrix cell: the verdict and what was measured (the bias ± its standard error when biased, the
    smallest bias it would have detected with probability 0.9 when not)."""
    s = r.summary()
    v = r.verdict
    if v == "biased":
        t = f"biased {_pct(s['rel_bias'], '+.3f')} ± {_pct(s['stderr'])}"
        g = r.gate
        if g and g["p_value"] >= g["level"]:
            if g["pixel_failures"]:
                t = f"biased locally ({g['pixel_failures']} of {g['pixel_tests']} tiles)"
            else:   # neither test rejects: the colour-difference check did (colorchecker_furnace's ΔE2000)
                de, bound = _fmt(g.get("delta_e"), ".3g"), _fmt(g.get("delta_e_bound"), ".3g")
                t = f"biased: ΔE2000 {de} above its bound {bound}"
    elif v == "no bias detected":
        t = f"no bias detected; detects {_pct(s['min_detectable_bias'])}"
    elif v == "heavy-tailed":
        a = (r.gate.get("tail") or {}).get("alpha")
        t = "heavy-tailed" + (f" (tail index {a:.2f})" if a is not None else "")
    else:
        t = v
    if r.budget and r.budget["capped"]:
        t += " (capped)"
    if r.flags:
        t += " [" + "; ".join(r.flags) + "]"
    return t


def matrix(rep: dict) -> tuple[list[str], list[list[tuple[str, str]]]]:
    """Rows × renderers: each cell (text, verdict)."""
    names = rep["renderers"]
    out = []
    for label in rep["rows"]:
        line = [(label, "")]
        for name in names:
            r = next((x for x in rep["runs"] if x.row.label == label and x.renderer == name), None)
            line.append((cell(r), r.verdict) if r else ("–", ""))
        out.append(line)
    return ["row"] + names, out


def headline(rep: dict) -> tuple[list[str], list[list[str]]]:
    """Per row and renderer: the verdict and the power it had (the smallest relative bias detected with
    probability 0.9 at the run's level and, with --detect, the power at the target bias)."""
    det = rep.get("detect")
    head = ["row", "renderer", "verdict", "relative bias ± s.e.", "z", "p", "detectable bias (power 0.9)"]
    head += [f"power at {_pct(det, '.3g')}"] if det else []
    head += ["spp", "seconds", "model judged", "what was measured"]
    rows = []
    for r in rep["runs"]:
        s = r.summary()
        ok = r.status == "ok"
        line = [r.row.label, r.renderer, r.verdict,
                f"{_pct(s['rel_bias'], '+.3f')} ± {_pct(s['stderr'])}" if ok else "–",
                _fmt(s["z"], "+.2f") if ok else "–", _fmt(s["p_value"], ".3g") if ok else "–",
                _pct(s["min_detectable_bias"]) if ok else "–"]
        if det:
            pw = (r.budget or {}).get("power_at_target")
            line.append(_fmt(pw, ".3f") if ok and pw is not None else "–")
        line += [str(s["spp"]) if ok else "–", _fmt(s["seconds"], ".3g") if ok else "–", s["model"],
                 r.verdict_text]
        rows.append(line)
    return head, rows


def tables(rep: dict) -> tuple[list[str], list[list[str]], list[str], list[list[str]]]:
    vh = ["row", "renderer", "parameters", "spp", "expected", "measured", "z", "p", "min detectable bias",
          "verdict", "slope (N)", "slope (t)", "efficiency ratio", "throughput ratio"]
    vr = []
    mh = ["row", "renderer", "spp", "seconds", "samples/s", "RMSE", "relMSE", "SMAPE", "PSNR dB", "SSIM", "FLIP",
          "ΔE2000", "efficiency 1/(MSE·t)"]
    mr = []
    for r in rep["runs"]:
        par = json.dumps(r.row.params, default=_jsonable)
        if r.status != "ok":
            vr.append([r.row.label, r.renderer, par, "–", "–", "–", "–", "–", "–", r.verdict_text, "–", "–", "–",
                       "–"])
            continue
        g = r.gate
        vr.append([r.row.label, r.renderer, par, str(g["spp"]), _fmt(g["expected_mean"], ".6g"),
                   _fmt(g["measured_mean"], ".6g"), _fmt(g["z"], "+.2f"), _fmt(g["p_value"], ".3g"),
                   f"{100 * g['min_detectable_bias']:.3f} %", r.verdict, _fmt(r.slope_spp, "+.3f"),
                   _fmt(r.slope_time, "+.3f"), _fmt(r.info.get("efficiency_ratio_vs_reference"), ".3g"),
                   _fmt(r.info.get("throughput_ratio_vs_reference"), ".3g")])
        for p in r.points:
            m = p["metrics"]
            mr.append([r.row.label, r.renderer, str(p["spp"]), _fmt(p["render_seconds"], ".3g"),
                       _fmt(p["samples_per_second"], ".3g"), _fmt(m["rmse"]), _fmt(m.get("relmse")),
                       _fmt(m.get("smape")), _fmt(m.get("psnr"), ".2f"), _fmt(m.get("ssim")), _fmt(m.get("flip")),
                       _fmt(m.get("delta_e2000")), _fmt(m.get("efficiency"), ".4g")])
    return vh, vr, mh, mr


def budget_lines(rep: dict) -> list[str]:
    """With --detect: the target, and each row and renderer the cap kept from it (what it reached)."""
    det = rep.get("detect")
    if not det:
        return []
    cap = rep.get("max_seconds")
    out = [f"Budgets: each row's samples chosen from a pilot render for a smallest detectable relative bias of "
           f"{_pct(det, '.3g')} (power 0.9 at the per-test level {rep['level_per_test']:.3g})"
           + (f", each renderer's renders capped at {cap:g} s per row." if cap else ".")]
    for r in rep["runs"]:
        b = r.budget
        if not b:
            continue
        if b["capped"]:
            out.append(f"{r.row.label} / {r.renderer}: the cap kept it at {b['spp']} spp, detectable bias "
                       f"{_pct(b.get('reached'), '.3g')} (target {_pct(det, '.3g')}; the pilot's "
                       f"{b['pilot_spp']} spp gave {_pct(b['pilot_min_detectable_bias'], '.3g')})")
        elif b.get("reason"):
            out.append(f"{r.row.label} / {r.renderer}: {b['reason']}")
    return out


def _md_table(head, rows) -> list[str]:
    esc = lambda s: str(s).replace("|", "\\|")  # noqa: E731
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)] + [
        "| " + " | ".join(esc(c) for c in row) + " |" for row in rows]


def _html_table(head, rows) -> str:
    h = "".join(f"<th>{html.escape(c)}</th>" for c in head)
    b = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><thead><tr>{h}</tr></thead><tbody>{b}</tbody></table>"


def _html_matrix(head, rows) -> str:
    h = "".join(f"<th>{html.escape(c)}</th>" for c in head)
    b = "".join("<tr>" + "".join(
        f'<td class="v" style="background:{COLOURS.get(v, "#fff")}" title="{html.escape(v)}">{html.escape(t)}</td>'
        if v else f"<th>{html.escape(t)}</th>" for t, v in row) + "</tr>" for row in rows)
    return f'<table class="matrix"><thead><tr>{h}</tr></thead><tbody>{b}</tbody></table>'


def to_json(rep: dict, title: str) -> dict:
    out = {k: v for k, v in rep.items() if k != "runs"}
    out["title"] = title
    out["runs"] = [r.as_dict() for r in rep["runs"]]
    return out


def write(rep: dict, out: Path, title: str, command: str = "") -> dict:
    """Write report.html, report.md, report.json and the PNGs into `out`; returns the paths. The reports lead
    with the verdict matrix (rows × renderers) and the headline table (verdict and power per row and
    renderer), then the error against time; build flags, environment and the per-count metrics follow, folded."""
    out = Path(out)
    rep.setdefault("environment", environment(rep["runs"]))
    rep["command"] = command
    mhd, mrows = matrix(rep)
    hh, hr = headline(rep)
    vh, vr, mh, mr = tables(rep)
    figs = {"error_vs_time.png": plot_error_vs_time(rep)}
    for label in rep["rows"]:
        png = plot_images(rep, label)
        if png:
            figs[f"images_{label}.png"] = png
    env = rep["environment"]
    dev = env.get("device") or {}
    flags = sorted({" ".join(r.info.get("build_options", [])) for r in rep["runs"] if r.info.get("build_options")})
    biased = rep["biased_renderers"]
    heavy, miscal = rep.get("heavy_tailed_renderers", []), rep.get("miscalibrated_renderers", [])
    failed = rep.get("failed_renderers", [])
    summary = (f"Family-wise false-alarm budget α = {rep['alpha']:g} over {rep['tests']} tests (Šidák level "
               f"{rep['level_per_test']:.3g} each); seed {rep['seed']}. "
               + (f"**Biased: {', '.join(biased)}.**" if biased else "No renderer was found biased.")
               + (f" **Heavy-tailed: {', '.join(heavy)}.**" if heavy else "")
               + (f" **Variance miscalibrated: {', '.join(miscal)}.**" if miscal else "")
               + (f" **Failed: {', '.join(failed)}.**" if failed else "")
               # the capacity --detect and --max-seconds budgets were timed on
               + (f" The reference tracer rendered on a Dask cluster: {cluster.describe(rep['cluster'])}."
                  if rep.get("cluster") else ""))
    budgets = budget_lines(rep)
    cal = [f"{name}: {c['text']}" for name, c in rep.get("variance_calibration", {}).items()]
    envline = (f"Device: {dev.get('platform', '?')} / {dev.get('device', '?')} (driver {dev.get('driver_version', '?')}); "
               f"Python {env['python']}; {env['platform']}; packages: "
               + ", ".join(f"{k} {v}" for k, v in env["packages"].items() if v))
    words = ("Verdicts: biased (relative bias ± standard error, z, p), no bias detected (with the smallest "
             "relative bias the test detects with probability 0.9: not a proof of unbiasedness), heavy-tailed, "
             "non-finite, not translatable (the reason), failed (the renderer's error).")
    md = [f"# {title}", "", f"`{command}`" if command else "", "", summary, ""] + (
        [budgets[0], ""] + [f"- {x}" for x in budgets[1:]] + ([""] if budgets[1:] else []) if budgets else []) + [
        "## Verdicts", "", words, ""] + _md_table(mhd, [[t for t, _ in row] for row in mrows]) + [
        "", "## Verdict and power per row and renderer", ""] + _md_table(hh, hr) + [
        "", "## Variance calibration", ""] + [f"- {x}" for x in cal] + [
        "", "## Error against time", "", "![error against time](error_vs_time.png)", "",
        "<details><summary>Build flags, environment, gate figures and metrics at every sample count</summary>", "",
        envline, "", "Build flags: " + ("; ".join(f"`{f}`" for f in flags) if flags else "–"), "",
        "### Gate figures (largest sample count)", ""] + _md_table(vh, vr) + [
        "", "### Metrics at every sample count", "",
        "PSNR and SSIM use the data range max(e) − min(0, min(e)) of the expected image; relMSE uses ε = "
        "1e-2; FLIP is HDR-FLIP; ΔE2000 is the mean over pixels.", ""] + _md_table(mh, mr) + ["", "</details>", "",
                                                                                           "## Images", ""]
    for name in figs:
        if name.startswith("images_"):
            md += [f"### {name[7:-4]}", "", f"![{name}]({name})", ""]
    md_text = "\n".join(md) + "\n"
    img = lambda name: f'<img alt="{name}" src="data:image/png;base64,{base64.b64encode(figs[name]).decode()}">'  # noqa
    body = [f"<h1>{html.escape(title)}</h1>", f"<p><code>{html.escape(command)}</code></p>" if command else "",
            f"<p>{html.escape(summary.replace('**', ''))}</p>",
            "<h2>Verdicts</h2>", _html_matrix(mhd, mrows), f"<p class='note'>{html.escape(words)}</p>"]
    if budgets:
        body += [f"<p>{html.escape(budgets[0])}</p>"] + (
            ["<ul>" + "".join(f"<li>{html.escape(x)}</li>" for x in budgets[1:]) + "</ul>"] if budgets[1:] else [])
    body += ["<h2>Verdict and power per row and renderer</h2>", _html_table(hh, hr),
             "<h2>Variance calibration</h2>", "<ul>" + "".join(f"<li>{html.escape(x)}</li>" for x in cal) + "</ul>",
             "<h2>Error against time</h2>", img("error_vs_time.png"),
             "<details><summary>Build flags, environment, gate figures and metrics at every sample count</summary>",
             f"<p>{html.escape(envline)}</p>", "<p>Build flags: " + html.escape("; ".join(flags) or "–") + "</p>",
             "<h3>Gate figures (largest sample count)</h3>", _html_table(vh, vr),
             "<h3>Metrics at every sample count</h3>", _html_table(mh, mr), "</details>",
             "<details><summary>Images: rendered, expected, z-score</summary>"]
    for name in figs:
        if name.startswith("images_"):
            body += [f"<h3>{html.escape(name[7:-4])}</h3>", img(name)]
    body.append("</details>")
    page = ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>" + html.escape(title) + "</title><style>"
            "body{font-family:sans-serif;margin:1.5em;font-size:13px}table{border-collapse:collapse;margin:.5em 0}"
            "td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}th{background:#eee}"
            "td:nth-child(-n+2){text-align:left}table.matrix td{text-align:left;min-width:12em}"
            "table.matrix th{text-align:left}.note{color:#555}summary{cursor:pointer;margin:.8em 0;font-weight:bold}"
            "</style></head><body>" + "\n".join(body) + "</body></html>\n")
    js = json.dumps(to_json(rep, title), indent=1, default=_jsonable)
    for name, data in figs.items():
        _write(out / name, data)
    _write(out / "report.json", js)
    _write(out / "report.md", md_text)
    _write(out / "report.html", page)
    return {"html": out / "report.html", "md": out / "report.md", "json": out / "report.json"}


def _jsonable(x):
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, tuple):
        return list(x)
    return str(x)
