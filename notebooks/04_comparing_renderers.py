# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     notebook_metadata_filter: -jupytext.text_representation.jupytext_version,-jupytext.text_representation.format_version
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 4. Comparing renderers
#
# Two renderers — or two settings of one — that both converge to the right answer differ in how fast they get
# there. For an unbiased Monte Carlo estimator with per-sample variance $\sigma^2$, the error of a pixel after
# $N$ samples is $\sigma/\sqrt N$, so
#
# $$\mathrm{RMSE}(N) = \frac{\bar\sigma}{\sqrt N}, \qquad \log\mathrm{RMSE} = \log\bar\sigma - \tfrac12 \log N ,$$
#
# a line of slope −½ on log–log axes, against $N$ and — when the time per sample is constant — against the
# render time $t$. The figure of merit is the efficiency $1/(\mathrm{MSE}\cdot t)$, independent of $N$ for such a
# renderer: a renderer twice as efficient reaches the same error in half the time. A biased renderer has
# $\mathrm{MSE} = \sigma^2/N + b^2$: its curve bends over into a plateau at the bias $b$.
#
# This notebook compares the reference tracer with itself in other settings through fredholm's public API
# (`fredholm.adapters`, `fredholm.compare`, `fredholm.metrics`, `fredholm.report`), plants a renderer that is
# 1 % too bright and reads the verdict that names it. Set `FREDHOLM_NOTEBOOK_SCALE` (default 1) to scale the
# sample counts; the test suite runs it at 0.05.

# %%
import os
import tempfile
from pathlib import Path

import matplotlib

if not os.environ.get("DISPLAY") and "MPLBACKEND" not in os.environ:
    matplotlib.use("Agg")  # headless: draw to files, not windows
import matplotlib.pyplot as plt
import matplotlib.ticker
import numpy as np
from scipy import stats

import analytic_cases
from fredholm import adapters, compare, gate, metrics, report
from fredholm.adapters import exr_dir
from reference_renderer.moments import Moments

SCALE = float(os.environ.get("FREDHOLM_NOTEBOOK_SCALE", "1"))
OUT = os.environ.get("FREDHOLM_NOTEBOOK_OUT")  # a directory: figures are also saved there


def series(top, least=256, start=16):
    """A geometric series of sample counts ×4 from ``start`` up to top·SCALE (at least ``least``)."""
    top = max(least, int(top * SCALE))
    return tuple(int(start * 4 ** k) for k in range(12) if start * 4 ** k <= top)


def plain_log(*axes):
    """Log axes labelled at the decades only."""
    for ax in axes:
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())


def show(fig, name):
    if OUT:
        fig.savefig(os.path.join(OUT, name + ".png"), dpi=90, bbox_inches="tight")
    plt.show()


# %% [markdown]
# ## Error against run time
#
# A renderer is an adapter (`fredholm.adapters.get(spec)`): `reference` is the tracer in fp32, `reference:f64`
# the same in double precision, `reference:nonee` with next-event estimation turned off. `compare.run` renders
# each row of the plan (a case at one setting) at a geometric series of sample counts with independent seeds,
# times each render apart from its kernel build, and computes the metrics of `fredholm.metrics` against the
# case's closed form at every count. Two rows: the interior sphere at ρ = 0.9 with NEE (the emitter is the
# whole wall) and the convex furnace (a Lambertian sphere in a constant environment).
#
# Mitsuba 3 is optional: when `import mitsuba` works, its `scalar_rgb` variant joins the comparison.

# %%
counts = series(4096)
rows = [compare.Row("interior_sphere_rho0.9_nee", "interior_sphere",
                    {"rho": 0.9, "nee": True, "width": 32, "height": 32}, counts),
        compare.Row("convex_furnace", "convex_furnace", {"width": 32}, counts)]
renderers = [adapters.get(s) for s in ("reference", "reference:f64", "reference:nonee")]
try:
    import mitsuba  # noqa: F401

    renderers.append(adapters.get("mitsuba:scalar_rgb"))
except ImportError:
    print("Mitsuba 3 is not installed (pip install -e '.[mitsuba]' adds it): skipped.")
rep = compare.run(renderers, rows, seed=1)

fig, axs = plt.subplots(2, len(rows), figsize=(6 * len(rows), 7.2), squeeze=False)
for col, row in enumerate(rows):
    first = None
    for i, run in enumerate(r for r in rep["runs"] if r.row is row):
        if run.status != "ok":
            print(f"{row.label}: {run.renderer} skipped: {run.reason}")
            continue
        n = np.array([p["spp"] for p in run.points])
        t = np.array([p["render_seconds"] for p in run.points])
        e = np.array([p["metrics"]["rmse"] for p in run.points])
        axs[0, col].loglog(t, e, "o-", ms=4, color=f"C{i}", label=f"{run.renderer} (slope {run.slope_time:+.2f})")
        axs[1, col].loglog(n, e, "o-", ms=4, color=f"C{i}", label=f"{run.renderer} (slope {run.slope_spp:+.2f})")
        first = first or (t[0], n[0], e[0])
    tt = np.geomspace(*axs[0, col].get_xlim(), 10)
    axs[0, col].loglog(tt, first[2] * (tt / first[0]) ** -0.5, "k:", lw=1, label="slope −½")
    nn = np.geomspace(counts[0], counts[-1], 10)
    axs[1, col].loglog(nn, first[2] * (nn / first[1]) ** -0.5, "k:", lw=1, label="slope −½")
    axs[0, col].set_title(row.label, fontsize=9)
    axs[0, col].set_xlabel("render seconds")
    axs[1, col].set_xlabel("samples per pixel N")
    for ax in axs[:, col]:
        ax.set_ylabel("RMSE")
        ax.legend(fontsize=7)
        plain_log(ax)
fig.tight_layout()
show(fig, "error_vs_time")

print(f"{'row':28s} {'renderer':18s} {'spp':>6s} {'RMSE':>9s} {'PSNR':>6s} {'SSIM':>6s} {'FLIP':>6s} "
      f"{'1/(MSE t)':>10s} {'eff. ratio':>10s} {'samples/s':>10s}")
for run in rep["runs"]:
    if run.status != "ok":
        continue
    p = run.points[-1]
    mt = p["metrics"]
    fmt = lambda x, f: "–" if x is None else format(x, f)  # noqa: E731
    print(f"{run.row.label:28s} {run.renderer:18s} {p['spp']:6d} {mt['rmse']:9.3g} {mt['psnr']:6.1f} "
          f"{fmt(mt['ssim'], '6.3f')} {fmt(mt['flip'], '6.3f')} {mt['efficiency']:10.3g} "
          f"{fmt(run.info.get('efficiency_ratio_vs_reference'), '10.2f')} {p['samples_per_second']:10.3g}")
for run in rep["runs"]:
    if run.status == "ok":
        print(f"{run.row.label:28s} {run.renderer:18s} {run.verdict}")

# %% [markdown]
# Against $N$ every curve has slope −½, as an unbiased estimator's must — though a slope alone proves little
# (next section); the verdicts printed last come from the gate's tests. `reference` and `reference:f64` lie on
# top of each other there: with the same seed they draw the same random numbers, so they trace the same paths
# and differ only by rounding — fp64 buys no accuracy in these scenes, only a lower throughput. Against time the
# curves are steeper than −½ at the small counts: a render has a fixed cost (a launch, reading back the
# moments), so the time grows by less than 4× from one count to the next while the error still halves; the −½
# holds once the samples dominate. NEE lowers the error per sample only a little on both rows, and costs a
# shadow ray at every vertex: inside an emitting sphere every direction a bounce samples already ends on the
# emitter, and on the convex furnace every path that leaves the sphere already sees the environment, so NEE has
# little to add here. The efficiency ratio is each renderer's $1/(\mathrm{MSE}\,t)$ at its largest count over
# the reference's. Mitsuba 3's `scalar_rgb`, when it runs, is named biased on the interior sphere: its analytic
# sphere seen from the inside renders about 1.5 % too bright at ρ = 0.9 (`reports/README.md`); its convex
# furnace is unbiased, with a lower variance per sample. At the test suite's scale the renders take
# milliseconds and a shared machine moves such times by tens of percent: quote ratios from a run at scale 1 (or
# from `fredholm compare`), measured side by side.
#
# `report.write` turns the same result into the report `fredholm report` and `fredholm compare` write: an HTML
# page, Markdown, JSON with every number, the device and the versions, and the images.

# %%
report_dir = Path(OUT) / "report" if OUT else Path(tempfile.mkdtemp(prefix="fredholm-report-"))
backend = matplotlib.get_backend()
paths = report.write(rep, report_dir, "fredholm compare (notebook 4)")
matplotlib.use(backend)  # report.write draws its images with Agg: back to the notebook's inline figures
print("report:", ", ".join(p.name for p in paths.values()), "in the report directory")

# %% [markdown]
# ## The −½ slope, and the bias a slope hides
#
# A planted biased renderer: an adapter that runs the reference tracer and multiplies every sample by 1.01
# (its mean by 1.01 and its $M_2$ by $1.01^2$). Its error is $\sqrt{\sigma^2/N + b^2}$ with $b = 0.01\,E$: the
# per-pixel RMSE (left) follows the −½ line while the noise dominates and only bends once
# $N \gtrsim (\sigma/b)^2$. The error of the whole-image mean (right) averages over all $P$ pixels, its noise is
# $\sigma/\sqrt{NP}$, and the 1 % floor shows $P$ times earlier — which is why the verdict below rests on the
# whole-image test and not on a convergence slope.


# %%
class TooBright(adapters.ReferenceAdapter):
    """The reference tracer with every sample multiplied by ``factor``: a renderer with a known bias."""

    def __init__(self, factor=1.01, **kw):
        super().__init__(**kw)
        self.factor = factor
        self.name = f"too_bright_{100 * (factor - 1):g}pct"

    def render_request(self, request):   # the call compare makes (fredholm.adapters.Request)
        r = super().render_request(request)
        m, f = r.moments, self.factor
        r.moments = Moments(m.n, m.mean * f, m.m2 * f * f, m.nan, m.inf)
        return r


params = {"rho": 0.5, "width": 8, "height": 8}
e = analytic_cases.get("interior_sphere").expected(**params)
E = float(e[..., 1].mean())
floor_counts = series(1 << 16, least=1 << 14, start=16)
fig, axs = plt.subplots(1, 2, figsize=(12, 3.8))
curves = {}
for i, ad in enumerate((adapters.get("reference"), TooBright())):
    rmse, rel, rel_se = [], [], []
    for j, n in enumerate(floor_counts):
        r = adapters.render(ad, adapters.Request("interior_sphere", params, spp=n, seed=500 + j))
        rmse.append(metrics.rmse(r.moments.mean, e))
        m, se = r.moments.image_mean()
        rel.append(m[1] / E - 1)
        rel_se.append(se[1] / E)
    print(f"{ad.name:18s} slope of RMSE against N: {metrics.convergence_slope(floor_counts, rmse):+.2f} over all "
          f"counts, {metrics.convergence_slope(floor_counts[-3:], rmse[-3:]):+.2f} over the last three")
    axs[0].loglog(floor_counts, rmse, "o-", ms=4, color=f"C{i}", label=ad.name)
    curves[ad.name] = rmse
    axs[1].errorbar(floor_counts, 100 * np.array(rel), yerr=200 * np.array(rel_se), fmt="o-", ms=4, color=f"C{i}",
                    capsize=2, label=f"{ad.name} ± 2 s.e.")
nn = np.array(floor_counts, float)
axs[0].loglog(nn, curves["reference"][0] * (nn / nn[0]) ** -0.5, "k:", lw=1, label="slope −½")
axs[0].axhline(0.01 * E, color="C1", ls="--", lw=1, label="the bias b = 1 % of E")
axs[0].set_xlabel("samples per pixel N")
axs[0].set_ylabel("per-pixel RMSE")
axs[0].legend(fontsize=8)
plain_log(axs[0])
axs[1].set_xscale("log")
axs[1].axhline(0, color="k", lw=0.8)
axs[1].axhline(1, color="C1", ls="--", lw=1)
axs[1].set_xlabel("samples per pixel N")
axs[1].set_ylabel("(image mean − E)/E  (%)")
axs[1].legend(fontsize=8)
fig.tight_layout()
show(fig, "bias_floor")

# %% [markdown]
# ## Reading a bias verdict
#
# `compare.run` runs the gate's tests on each renderer's largest count (`fredholm.gate.judge`): the whole-image
# z-test of the mean against the closed form, and per-pixel tests with a Holm–Šidák correction, all under one
# family-wise false-alarm budget α = 1e-3 split by Šidák over the run's tests. A renderer is named **biased**
# when the whole-image test rejects; the verdict gives the relative size of the bias, its standard error, z and
# p. Otherwise it says "no bias detected" and states the smallest bias the test would have found with
# probability 0.9 — a pass says nothing about biases smaller than that.

# %%
row = compare.Row("interior_sphere_rho0.5", "interior_sphere", {"rho": 0.5, "width": 32, "height": 32},
                  series(1024, least=1024, start=64))
verdict = compare.run([adapters.get("reference"), TooBright()], [row], seed=7)
for run in verdict["runs"]:
    print(f"{run.renderer:18s} {run.verdict_text}")
print("named biased:", verdict["biased_renderers"])

# %% [markdown]
# What the numbers mean: the measured bias is $(M - E)/E$, $M$ the mean over all pixels and $E$ the closed
# form's; its standard error $\sigma$ is $\sqrt{\sum_p s_p^2/n_p}/P$ ($s_p^2$ the per-sample variance of pixel $p$,
# $n_p$ its sample count; combined with a rounding floor of $10^{-5}E$ in fp32), given relative to $E$;
# $z = (M - E)/\sigma$ and $p$ its two-sided p-value, compared with the per-test level. The test rejects at
# $|z| > z_c$; a bias $b$ is detected with probability 0.9 when $|b|E/\sigma \ge z_c + z_{0.9}$ — the "would be
# detected" figure. Below, one render of the reference scaled by $1 + b$ for planted biases $b$ from −2 % to
# +2 %, judged at the level of the run above: z grows linearly in $b$, and the verdict flips once $|z|$ crosses
# $z_c$.

# %%
honest = next(r for r in verdict["runs"] if r.renderer == "reference")
base, spp_max = honest.last.moments, honest.points[-1]["spp"]
level = verdict["level_per_test"]
chk = gate.Check(row.label, row.case, row.params, "f32", spp_max)
b = np.linspace(-0.02, 0.02, 81)
res = [gate.judge(chk, Moments(base.n, base.mean * (1 + x), base.m2 * (1 + x) ** 2, base.nan, base.inf), level, 0.0)
       for x in b]
z = np.array([q.z for q in res])
p = np.array([q.p_value for q in res])
zc = float(stats.norm.isf(level / 2))
mdb = gate.judge(chk, base, level, 0.0).min_detectable_bias
fig, axs = plt.subplots(1, 2, figsize=(12, 3.6))
axs[0].plot(100 * b, z, "C0-", label="the reference's render × (1 + b)")
bright = next(r for r in verdict["runs"] if r.renderer != "reference").gate
bright_b = 100 * (bright["measured_mean"] / bright["expected_mean"] - 1)
axs[0].plot(bright_b, bright["z"], "C1o", label="too_bright_1pct in compare.run (same seed)")
axs[0].legend(fontsize=7, loc="lower right")
for s in (-1, 1):
    axs[0].axhline(s * zc, color="C3", ls="--", lw=1)
    axs[0].axvspan(0, s * 100 * mdb, color="0.9")
axs[0].set_xlabel("planted bias b (%)")
axs[0].set_ylabel("z of the whole-image test")
axs[0].set_title(f"dashed: ±z_c = {zc:.2f} at the level {level:.2g}; grey: |b| < {100 * mdb:.3f} % "
                 "(detected with probability < 0.9)", fontsize=8)
axs[1].semilogy(100 * b, np.maximum(p, 1e-300), "C0-")
axs[1].axhline(level, color="C3", ls="--", lw=1, label="per-test level")
axs[1].semilogy(bright_b, max(bright["p_value"], 1e-300), "C1o", label="too_bright_1pct")
axs[1].set_ylim(1e-60, 2)
axs[1].set_xlabel("planted bias b (%)")
axs[1].set_ylabel("p-value")
axs[1].legend(fontsize=8)
fig.tight_layout()
show(fig, "bias_verdict")

# %% [markdown]
# ## Another renderer's images: `exr:DIR`
#
# Any renderer can face the same test through a directory of EXRs, one per row, named `<label>.exr`
# (`fredholm export --out DIR` writes each row's scene for it): channels `R G B` for the mean, and when it can,
# `var.R var.G var.B` (per-sample variance) with an `spp` header attribute; `exr_dir.write_image` writes that
# layout. Here: the honest render written as it is, the same image 1 % too bright, and the honest one without
# its variance — where the standard error comes from the spread between pixels and the per-pixel tests are
# skipped.

# %%
root = Path(OUT) / "exr" if OUT else Path(tempfile.mkdtemp(prefix="fredholm-exr-"))
secs = honest.points[-1]["render_seconds"]
for name, factor, with_var in (("honest", 1.0, True), ("one_percent_bright", 1.01, True), ("no_variance", 1.0, False)):
    (root / name).mkdir(parents=True, exist_ok=True)
    exr_dir.write_image(root / name / f"{row.label}.exr", base.mean * factor,
                        base.variance * factor ** 2 if with_var else None, spp=spp_max, render_seconds=secs)
exr_row = compare.Row(row.label, row.case, row.params, (spp_max,))
exr = compare.run([adapters.get(f"exr:{root / n}") for n in ("honest", "one_percent_bright", "no_variance")],
                  [exr_row], seed=7)
for run in exr["runs"]:
    print(f"{Path(run.renderer).name:18s} {run.verdict_text}")
print("named biased:", [Path(x).name for x in exr["biased_renderers"]])
