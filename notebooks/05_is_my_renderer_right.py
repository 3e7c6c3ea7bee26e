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
# # 5. Is my renderer right?
#
# You have a renderer and want to know whether it solves the rendering equation. The recipe:
#
# 1. take a scene whose answer is known in closed form from `fredholm export`;
# 2. render it with your renderer and save the image — the mean and, if it can, each pixel's per-sample
#    variance — as an EXR;
# 3. judge the image against the closed form (`fredholm compare --renderer exr:DIR`, or `fredholm.compare.run`);
# 4. read the verdict: **biased**, with the size of the bias ± its standard error, z and p; or **no bias
#    detected**, always with the smallest bias the test would have found — never "correct": a test of finitely
#    many samples cannot tell a right renderer from one whose bias is below what it resolves;
# 5. if that smallest bias is larger than you care about, read off the samples a smaller one needs.
#
# "Your renderer" here is Mitsuba 3 when `import mitsuba` works; otherwise a stand-in with a bias planted so
# that you know the right answer: it reads the exported scene file, renders it with the reference tracer and
# multiplies every sample by 1.005 — 0.5 % too bright. Set `FREDHOLM_NOTEBOOK_SCALE` (default 1) to scale the
# sample counts; the test suite runs this at 0.05.

# %%
import json
import os
import tempfile
from pathlib import Path

import matplotlib

if not os.environ.get("DISPLAY") and "MPLBACKEND" not in os.environ:
    matplotlib.use("Agg")  # headless: draw to files, not windows
import matplotlib.pyplot as plt
import numpy as np
from scipy import stats

from fredholm import adapters, compare, export
from fredholm.adapters import exr_dir
from fredholm.stats import ROUNDING
from reference_renderer.render import render
from reference_renderer.scene import load_scene

SCALE = float(os.environ.get("FREDHOLM_NOTEBOOK_SCALE", "1"))
OUT = os.environ.get("FREDHOLM_NOTEBOOK_OUT")  # a directory: figures are also saved there
WORK = Path(OUT) / "my_renderer" if OUT else Path(tempfile.mkdtemp(prefix="fredholm-nb5-"))


def show(fig, name):
    if OUT:
        fig.savefig(os.path.join(OUT, name + ".png"), dpi=90, bbox_inches="tight")
    plt.show()


# %% [markdown]
# ## 1. A scene with a known answer
#
# The interior of a sphere with a Lambertian wall of albedo ρ = 0.5 that emits $L_e = 1$ everywhere: every
# pixel of any camera inside it sees $L_e/(1 - \rho) = 2$ (notebook 1 derives it). On the command line:
#
#     fredholm export interior_sphere --set rho=0.5 --set width=32 --set height=32 --out scenes/
#
# writes the scene as fredholm's JSON (and as Mitsuba 3 XML where it translates) and a manifest naming the EXR
# that `fredholm compare` will read back. Here the same through the Python function the command calls.

# %%
case, params = "interior_sphere", {"rho": 0.5, "width": 32, "height": 32}
label = compare.label_of(case, params)
scenes = WORK / "scenes"
manifest = export.export([(label, case, params)], scenes)
entry = manifest[label]
print(f"wrote scenes/{entry['json']}" + (f" and {entry['mitsuba_xml']}" if entry["mitsuba_xml"] else
                                           f" (no Mitsuba XML: {entry['mitsuba_reason']})"))
print(f"the renderer must write: scenes/{entry['expected_exr']}")
print(json.dumps({k: entry[k] for k in ("case", "width", "height")}))

# %% [markdown]
# ## 2. Render it
#
# The image goes to `<label>.exr`: channels `R G B` (the mean) and `var.R var.G var.B` (the per-sample variance
# of each pixel — the statistics need it to know how noisy each pixel is; without it they fall back on the
# spread between pixels), with the sample count in the header (`fredholm.adapters.exr_dir.write_image` writes
# that layout). With Mitsuba present, its adapter renders the exported scene itself.

# %%
SPP = max(4096, int(16384 * SCALE))
PLANTED = 1.005
try:
    import mitsuba  # noqa: F401

    mine = adapters.get("mitsuba:scalar_rgb")
    mine.name = "my renderer"
    print(f"my renderer: Mitsuba 3 scalar_rgb, {SPP} spp")
except ImportError:
    scene = load_scene(scenes / entry["json"])          # the file a renderer of yours would read
    r = render(scene, SPP, seed=2024)
    m = r.moments
    exr_dir.write_image(scenes / entry["expected_exr"], m.mean * PLANTED, m.variance * PLANTED ** 2, spp=SPP,
                        render_seconds=r.render_seconds)
    mine = adapters.get(f"exr:{scenes}")
    mine.name = "my renderer"
    print(f"my renderer: the stand-in, {100 * (PLANTED - 1):g} % too bright, {SPP} spp in {r.render_seconds:.2f} s")

# %% [markdown]
# ## 3. Judge it
#
# `compare.run` reads the image back and runs the gate's tests (`fredholm.gate.judge`) against the closed form:
# a z-test of the whole-image mean, per-pixel tests (Holm–Šidák), a tail index, all inside one family-wise
# false-alarm budget α = 1e-3. The reference tracer runs beside it on the same row at the same count: a
# renderer known to solve this scene, judged by the same test. Below, each pixel's
# $z = (\hat L - L)/\hat\sigma$: a 0.5 % bias is a fraction of one pixel's noise, invisible pixel by pixel
# (the maps look alike but for a shift of the mean); the whole-image mean pools all 1024 pixels and finds it.

# %%
row = compare.Row(label, case, params, (SPP,))
rep = compare.run([adapters.get("reference"), mine], [row], seed=7)
for run in rep["runs"]:
    print(f"{run.renderer:12s} {run.verdict_text}")
print("named biased:", rep["biased_renderers"])
level = rep["level_per_test"]
runs = {r.renderer: r for r in rep["runs"]}

import analytic_cases  # noqa: E402

e = analytic_cases.get(case).expected(**params)[..., 1]
fig, axs = plt.subplots(1, len(runs), figsize=(4.2 * len(runs), 3.4))
for ax, (name, run) in zip(axs, runs.items()):
    mm = run.last.moments
    zmap = (mm.mean[..., 1] - e) / np.sqrt(mm.variance_of_mean[..., 1])
    im = ax.imshow(zmap, vmin=-4, vmax=4, cmap="RdBu_r")
    ax.set_title(f"{name}: per-pixel z, mean {zmap.mean():+.2f}", fontsize=9)
    ax.axis("off")
fig.colorbar(im, ax=list(axs), fraction=0.03)
show(fig, "z_maps")

# %% [markdown]
# ## 4. Read the verdict and its power
#
# The verdict's numbers: the measured bias $(M - E)/E$ of the image mean $M$ against the closed form's $E$, its
# standard error $\sigma$ (from the per-pixel variances, relative to $E$), $z = (M - E)/(\sigma E)$ and the
# two-sided p-value against the per-test level. The test rejects at $|z| > z_c$; it detects a relative bias $b$
# with probability (its *power*)
#
# $$P(b) = \Phi\!\left(\frac{b}{\sigma} - z_c\right) + \Phi\!\left(-\frac{b}{\sigma} - z_c\right),$$
#
# 0.9 at the smallest detectable bias $b_{0.9} = (z_c + z_{0.9})\,\sigma$ the verdict quotes. A "no bias detected"
# with $b_{0.9} = 2\,\%$ says nothing about a 0.5 % error; the same words with $b_{0.9} = 0.1\,\%$ say a lot.

# %%
g = runs["my renderer"].gate
mdb = g["min_detectable_bias"]
zc = float(stats.norm.isf(level / 2))
b = np.linspace(0, 3 * mdb, 200)
fig, ax = plt.subplots(figsize=(6.5, 3.6))
ax.plot(100 * b, [compare.power_at(x, mdb, level) for x in b], "C0-", label="power P(b) of this render")
ax.axvline(100 * mdb, color="C0", ls=":", lw=1)
ax.axhline(0.9, color="k", ls=":", lw=1)
measured = g["measured_mean"] / g["expected_mean"] - 1
ax.axvline(100 * measured, color="C3", lw=1, label=f"measured: {100 * measured:+.3f} %")
ax.set_xlabel("relative bias b (%)")
ax.set_ylabel("probability the test rejects")
ax.set_title(f"level {level:.2g} per test (z_c = {zc:.2f}); dotted: b_0.9 = {100 * mdb:.3f} %", fontsize=9)
ax.legend(fontsize=8)
show(fig, "power")
print(f"power against 0.5 %: {compare.power_at(0.005, mdb, level):.3f}; "
      f"against 0.1 %: {compare.power_at(0.001, mdb, level):.3f}; b_0.9 = {100 * mdb:.3f} %")

# %% [markdown]
# ## 5. The budget a smaller bias needs
#
# $\sigma$ is a Monte Carlo standard error, so it falls as $1/\sqrt n$ with the samples per pixel, and so does
# $b_{0.9}$ — until the precision's rounding floor (the fp32 floor of the judge, $10^{-5}$ relative, times
# $z_c + z_{0.9}$) stops it:
#
# $$b_{0.9}(n)^2 = (b_{0.9}(n_0)^2 - f^2)\,\frac{n_0}{n} + f^2 , \qquad
#   n = n_0\,\frac{b_{0.9}(n_0)^2 - f^2}{b^2 - f^2}\ \text{for a target } b .$$
#
# The dots are the reference tracer's $b_{0.9}$ measured at four counts; the line is the law through the last.
# `fredholm compare --detect 0.05%` does this for you: it renders a pilot, reads its $b_{0.9}$, and renders each
# row at the count the target needs (`compare.choose_budget`, with 10 % to spare for the pilot's own error).

# %%
counts = [max(16, SPP // 64), max(32, SPP // 16), max(64, SPP // 4), SPP]
ref_mdb = []
for j, n in enumerate(counts):
    one = compare.run([adapters.get("reference")], [compare.Row(label, case, params, (n,))], seed=40 + j,
                      image_metrics=False)
    ref_mdb.append(one["runs"][0].gate["min_detectable_bias"])
floor = (zc + float(stats.norm.isf(0.1))) * ROUNDING["f32"]
target = 0.0005
budget = compare.choose_budget(SPP, mdb, None, target, floor, None)
nn = np.geomspace(counts[0], 2 * budget["spp"], 100)
fig, ax = plt.subplots(figsize=(6.5, 3.8))
ax.loglog(counts, 100 * np.array(ref_mdb), "C0o", label="reference: b_0.9 measured")
ax.loglog(nn, 100 * np.sqrt((mdb ** 2 - floor ** 2) * SPP / nn + floor ** 2), "C3-", lw=1,
          label="my renderer: b_0.9(n) from its render")
ax.axhline(100 * target, color="k", ls=":", lw=1, label="target 0.05 %")
ax.axvline(budget["spp"], color="C3", ls="--", lw=1, label=f"n = {budget['spp']} spp")
ax.set_xlabel("samples per pixel n")
ax.set_ylabel("smallest detectable bias b_0.9 (%)")
ax.legend(fontsize=8)
show(fig, "budget")
print(f"a bias of 0.05 % needs about {budget['spp']} spp per pixel ({budget['spp'] / SPP:.1f}× the {SPP} judged); "
      f"expected to reach b_0.9 = {100 * budget['projected']:.4f} %")
print(f"the command: fredholm compare --renderer reference --detect 0.05% {case} "
      + " ".join(f"--set {case}.{k}={v}" for k, v in params.items()))

# %% [markdown]
# What to take away. A verdict is a measurement with an error bar: "biased: +0.50 % ± 0.03 %" names a size, and
# "no bias detected … a bias of 0.1 % would be detected" names what was ruled out. Halving the bias you can see
# costs four times the samples; past the rounding floor no count helps, and fp64 (`--precision f64`) lowers
# the floor. A renderer whose images are not solutions of this scene's equation — Mitsuba's analytic sphere
# seen from inside, about 1.5 % too bright at ρ = 0.9 (`reports/README.md`) — is named whatever you call it.
