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
# # 3. Spectral and time
#
# The rendering equation holds at every wavelength λ on its own: without fluorescence light of one wavelength
# never turns into another, so a spectral renderer solves a family of equations
#
# $$L(x, \omega_o, \lambda) = L_e(x, \omega_o, \lambda) + \int_\Omega f_r(x, \omega_i, \omega_o, \lambda)\,
# L(x', -\omega_i, \lambda) \cos\theta_i\, d\omega_i ,$$
#
# and a pixel records an integral over λ: the film of fredholm measures CIE 1931 XYZ,
#
# $$X = \frac{\int_{360}^{830} L(\lambda)\, \bar x(\lambda)\, d\lambda}{\int_{360}^{830} \bar y(\lambda)\, d\lambda}
# \quad (Y, Z \text{ alike}),$$
#
# normalized so that a constant spectral radiance 1 gives $Y = 1$. This notebook goes from a spectrum to XYZ,
# shows how the tracer samples wavelengths (hero wavelengths) and what its estimator weight is, renders the
# spectral interior sphere with a reflectance step — where averaging ρ over λ before solving gives the wrong
# answer — and the 24 ColorChecker patches in a D65 furnace against colour-science. Then time: a pixel as the
# average of the image over the camera's shutter — motion blur of a moving emitter against its exact trapezoid
# profile, a zero-length shutter, very fast motion, and an emission L_e(t) varying during the shutter. Set
# `FREDHOLM_NOTEBOOK_SCALE` (default 1) to scale every sample count; the test suite runs it at 0.05.

# %%
import os
import warnings

import matplotlib

if not os.environ.get("DISPLAY") and "MPLBACKEND" not in os.environ:
    matplotlib.use("Agg")  # headless: draw to files, not windows
import matplotlib.pyplot as plt
import numpy as np

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # colour-science warns about optional packages it does not need here
    import colour
# colour-science says when it aligns a table to its CMFs' shape (sd_to_XYZ below); that is expected here
warnings.filterwarnings("ignore", category=colour.utilities.ColourRuntimeWarning)

from analytic_cases import colorchecker_furnace, moving_box, spectral_sphere, time_emission
from fredholm import gate
from fredholm.stats import sidak_level
from reference_renderer import spectra
from reference_renderer.render import render
from reference_renderer.scene import Film

SCALE = float(os.environ.get("FREDHOLM_NOTEBOOK_SCALE", "1"))
OUT = os.environ.get("FREDHOLM_NOTEBOOK_OUT")  # a directory: figures are also saved there


def spp(n, least=16):
    """A sample count scaled by the notebook's size knob."""
    return max(least, int(n * SCALE))


def show(fig, name):
    if OUT:
        fig.savefig(os.path.join(OUT, name + ".png"), dpi=90, bbox_inches="tight")
    plt.show()


def display_srgb(rgb):
    """Linear sRGB → displayable sRGB (clipped to [0, 1], then the sRGB transfer curve)."""
    return np.asarray(colour.cctf_encoding(np.clip(np.asarray(rgb, np.float64), 0.0, 1.0)))


# %% [markdown]
# ## From a spectrum to XYZ
#
# Every spectrum of a scene (`reference_renderer/spectra.py`) is held as the nodes of a piecewise-linear
# function of λ, a repeated node being a jump: a CIE illuminant or a ColorChecker reflectance at its own 5-nm
# nodes, a blackbody through `colour.sd_blackbody`, a reflectance step, a box line a few nm wide. The
# colour-matching functions are colour-science's CIE 1931 2° table at 1 nm. Between two consecutive nodes of
# all the factors, $L\,\bar x$ is a polynomial, so `spectra.xyz_of` integrates it exactly by Gauss–Legendre on
# each piece: no resampling, and a 1-nm line is not lost between samples.
#
# The right panel is the film's answer for the 24 ColorChecker patches lit by D65: each patch's reflectance
# times D65, integrated against the CMFs, turned into linear sRGB with colour-science's matrix
# (`spectra.reflectance_to_rgb`, white → (1, 1, 1)) and displayed.

# %%
lam = np.linspace(360, 830, 941)
nodes, cmfs = spectra.cmf_table()
examples = {
    "D65 (Y = 1)": spectra.illuminant("D65"),
    "blackbody 3000 K (Y = 1)": spectra.blackbody(3000.0),
    "ColorChecker 'red' (reflectance)": spectra.colorchecker("red"),
    "step 0.9 | 0.1 at 550 nm": spectra.steps([550.0], [0.9, 0.1]),
    "line 10 nm at 600 nm, 0.05": spectra.line(600.0, 10.0, 0.05),
}
names = spectra.checker_names()
swatches = np.array([spectra.reflectance_to_rgb(spectra.colorchecker(i)) for i in range(24)])

fig, axs = plt.subplots(1, 3, figsize=(14, 3.6), gridspec_kw={"width_ratios": [1, 1.3, 1]})
for k, (c, label) in enumerate(zip(("C3", "C2", "C0"), ("x̄", "ȳ", "z̄"))):
    axs[0].plot(nodes, cmfs[:, k], color=c, label=label)
axs[0].set_xlabel("λ (nm)")
axs[0].set_title("CIE 1931 2° matching functions", fontsize=9)
axs[0].legend(fontsize=8)
for label, s in examples.items():
    axs[1].plot(lam, s(lam), label=label)
axs[1].set_xlabel("λ (nm)")
axs[1].set_title("spectra of a scene: exact nodes, linear in between", fontsize=9)
axs[1].legend(fontsize=7)
axs[2].imshow(display_srgb(swatches.reshape(4, 6, 3)))
for i in range(24):
    axs[2].text(i % 6, i // 6, str(i), ha="center", va="center", fontsize=7,
                color="w" if swatches[i, 1] < 0.2 else "k")
axs[2].set_title("ColorChecker under D65 through the film", fontsize=9)
axs[2].axis("off")
fig.tight_layout()
show(fig, "spectra_to_xyz")

# XYZ of each function itself, read as a spectral radiance (a reflectance is lit by nothing here)
for label, s in examples.items():
    xyz = spectra.xyz_of_spectrum(s)
    print(f"{label:34s} XYZ = {np.array2string(xyz, precision=4)}   linear sRGB = "
          f"{np.array2string(spectra.xyz_to_linear_srgb(xyz), precision=4)}")

# %% [markdown]
# The film against colour-science's own colorimetry: `colour.sd_to_XYZ` (ASTM E308 weighting tables, the
# result divided by 100 so that D65 has $Y = 1$) against the exact integral of the same tables' linear
# interpolants. They differ by a few parts in 10⁴ — the method gap that the ColorChecker case below adds to its
# ΔE bound.

# %%
d65 = spectra.illuminant("D65")
for i in (0, 5, 14, 18):
    rho = spectra.colorchecker(i)
    ours = spectra.xyz_of(lambda l, rho=rho: rho(l) * d65(l), np.concatenate([rho.breakpoints(), d65.breakpoints()]))
    theirs, _, _ = colorchecker_furnace.reference(i)
    print(f"patch {i:2d} {names[i]:14s} film {np.array2string(ours, precision=5)}   colour-science "
          f"{np.array2string(theirs, precision=5)}   largest relative difference "
          f"{np.max(np.abs(ours / theirs - 1)):.1e}")

# %% [markdown]
# ## Hero wavelengths and the estimator weight
#
# A path carries four wavelengths (Wilkie et al. 2014, "Hero wavelength spectral sampling"): one uniform
# number $u$ gives the hero $\lambda_0 = 360 + 470u$ nm and three more rotated by a quarter of the range,
#
# $$\lambda_j = 360 + 470\,\big((u + j/4) \bmod 1\big), \qquad j = 0, \dots, 3 .$$
#
# Each $\lambda_j$ alone is uniform on $[360, 830)$, with pdf $p(\lambda) = 1/470$ nm⁻¹, so averaging the four
# one-wavelength estimators gives the estimator of $\int f\, d\lambda$
#
# $$\frac14 \sum_{j=0}^{3} \frac{f(\lambda_j)}{p(\lambda_j)} = \frac{470}{4} \sum_{j=0}^{3} f(\lambda_j):$$
#
# every wavelength has the same, bounded weight 470/4 nm. The four are stratified — one per quarter of the range
# after rotation — so they are better than four independent wavelengths.
#
# The tracer also importance-samples them: it rotates $u$ in probability rather than in nm,
# $u_j = (u + j/4) \bmod 1$, and maps each $u_j$ through the inverse CDF of a pdf $p(\lambda)$ that follows the
# scene's emitted spectra weighted by $\bar x + \bar y + \bar z$ and by the radiance factor of a closed enclosure,
# $\sum_{j \le k} \hat\rho^j$ with $\hat\rho(\lambda)$ the largest albedo of the scene, with a quarter kept uniform
# (`spectra.wavelength_cdf`, piecewise constant on 1-nm bins). Each $\lambda_j$ then has pdf $p$ and weight
# $1/(4p(\lambda_j))$, at most $470/(4 \cdot 0.25)$. A 1-nm emission line gets most of the samples instead of
# one in 470. Left: the four wavelengths against $u$ for uniform hero sampling (the dots: one path, $u = 0.3$).
# Right: the per-sample estimate of $Y$ for a constant spectral radiance 1 (exact answer 1) with one
# wavelength (weight 470), four independent ones, the four hero wavelengths, and the importance-sampled four.

# %%
u = np.linspace(0, 1, 1001, endpoint=False)
heros = 360 + 470 * ((u[:, None] + np.arange(4) / 4) % 1)
fig, axs = plt.subplots(1, 2, figsize=(12, 3.6))
for j in range(4):
    axs[0].plot(u, heros[:, j], ".", ms=1, color=f"C{j}", label=f"λ_{j}")
u0 = 0.3
l0 = 360 + 470 * ((u0 + np.arange(4) / 4) % 1)
axs[0].plot([u0] * 4, l0, "ko", ms=5)
axs[0].set_xlabel("u")
axs[0].set_ylabel("λ_j (nm)")
axs[0].set_title(f"u = {u0}: λ = " + ", ".join(f"{x:.1f}" for x in l0) + " nm", fontsize=9)
axs[0].legend(fontsize=8, markerscale=8)

ybar = lambda l: spectra.cmf(l)[..., 1] / spectra.y_integral()  # noqa: E731  ȳ/∫ȳ: its integral is 1
rng = np.random.default_rng(0)
n = 200000
one = 470 * ybar(360 + 470 * rng.random(n))
four_indep = 470 / 4 * ybar(360 + 470 * rng.random((n, 4))).sum(1)
hero = 470 / 4 * ybar(360 + 470 * ((rng.random(n)[:, None] + np.arange(4) / 4) % 1)).sum(1)
cdf = spectra.wavelength_cdf([spectra.constant(1.0)])   # what the tracer samples for this scene
lam_is, p_is = spectra.sample_wavelengths(cdf, rng.random(n))
hero_is = (ybar(lam_is) / (4 * p_is)).sum(1)
est = {"one λ, weight 470": one, "four independent λ, weight 470/4": four_indep, "four hero λ, weight 470/4": hero,
       "four hero λ, importance-sampled": hero_is}
for label, v in est.items():
    axs[1].hist(v, bins=120, range=(0, 5), histtype="step", density=True, label=f"{label}: s.d. {v.std():.3f}")
axs[1].axvline(1, color="k", ls=":", lw=1)
axs[1].set_xlabel("per-sample estimate of Y (exact: 1)")
axs[1].set_yscale("log")
axs[1].legend(fontsize=7)
show(fig, "hero_wavelengths")

# %% [markdown]
# The tracer does exactly this: a sphere of constant spectral radiance 1 seen directly (`max_depth` 0, albedo
# 0) has $Y = 1$ in every pixel, and the spread of its samples is the importance-sampled hero estimator's spread
# computed above.

# %%
r = render(spectral_sphere.scene(rho="constant", rho_hi=0.0, max_depth=0, width=16, height=16), spp(4096, 256),
           seed=1)
m, se = r.moments.image_mean()
print(f"rendered Y = {m[1]:.5f} ± {se[1]:.5f} (exact 1); per-sample s.d. of Y: rendered "
      f"{np.sqrt(r.moments.variance[..., 1].mean()):.4f}, importance-sampled hero estimator {hero_is.std():.4f}, "
      f"uniform hero {hero.std():.4f}, one wavelength {one.std():.4f}")
print("build flags:", " ".join(o for o in r.build.options if o.startswith("-D")))

# %% [markdown]
# ## The spectral step sphere against the ρ-averaged answer
#
# `analytic_cases/spectral_sphere.py`: inside a Lambertian sphere every wavelength obeys the interior-sphere
# equation on its own, so $L(\lambda) = L_e(\lambda)/(1 - \rho(\lambda))$ (truncated at $k$ scattering events:
# $L_e(1 - \rho^{k+1})/(1 - \rho)$), and the film integrates that against the CMFs. With a step albedo — 0.9
# below 550 nm, 0.1 above — the spectrum of the answer is 10 below 550 nm and 1.11 above. A renderer that
# averages the albedo over λ first, $\bar\rho = \frac{1}{470}\int\rho\,d\lambda = 0.423$, solves one grey
# equation and predicts the flat 1.73 everywhere: a $Y$ 64 % too low. Left: the render with 47 spectral bins
# of 10 nm (`Film(bins=47)`) against both. Right: $Y$ against `max_depth` for both closed forms.

# %%
sc = spectral_sphere.scene(width=8, height=8)
sc.film = Film(mode="spectral", bins=47)
sc.validate()
r = render(sc, spp(8192, 512), seed=2)
mean, var = r.moments.mean, r.moments.variance_of_mean
bins = mean[..., 3:].mean(axis=(0, 1))
bins_se = np.sqrt(var[..., 3:].sum(axis=(0, 1))) / (8 * 8)
centers = spectra.bin_centers(47)
p = spectral_sphere.params()
rho = spectral_sphere.albedo(p)
rho_bar = float(spectra.integrate(rho, rho.breakpoints()) / spectra.LAMBDA_RANGE)

fig, axs = plt.subplots(1, 2, figsize=(12, 3.8))
axs[0].plot(lam, 1 / (1 - rho(lam)), "k-", lw=1, label="L_e/(1 − ρ(λ)) per wavelength")
axs[0].axhline(1 / (1 - rho_bar), color="C3", ls="--", lw=1, label=f"L_e/(1 − ρ̄), ρ̄ = {rho_bar:.3f}")
axs[0].errorbar(centers, bins, yerr=2 * bins_se, fmt="o", ms=3, color="C0", label="render, 10-nm bins ± 2 s.e.")
axs[0].set_xlabel("λ (nm)")
axs[0].set_ylabel("spectral radiance / L_e")
axs[0].legend(fontsize=8)

depths = np.arange(0, 7)
y_spec = [spectral_sphere.expected_xyz(max_depth=int(k))[1] for k in depths]
y_avg = [spectral_sphere.expected_xyz(max_depth=int(k), solution="averaged")[1] for k in depths]
est, err = [], []
for k in depths:
    rk = render(spectral_sphere.scene(max_depth=int(k), width=8, height=8), spp(4096, 256), seed=10 + int(k))
    mk, sk = rk.moments.image_mean()
    est.append(mk[1])
    err.append(2 * sk[1])
axs[1].plot(depths, y_spec, "k-", lw=1, label="per-λ closed form")
axs[1].plot(depths, y_avg, "C3--", lw=1, label="ρ-averaged closed form")
axs[1].errorbar(depths, est, yerr=err, fmt="o", ms=4, color="C0", label="render ± 2 s.e.")
axs[1].set_xlabel("max_depth k")
axs[1].set_ylabel("Y")
axs[1].legend(fontsize=8)
fig.tight_layout()
show(fig, "step_sphere")

y_measured = r.moments.image_mean()[0][1]
for solution in ("spectral", "averaged"):
    chk = gate.Check(solution, "spectral_sphere", {"width": 8, "height": 8, "solution": solution}, "f32", r.spp)
    res = gate.judge(chk, r.moments, sidak_level(1e-3, gate.tests_per_check(chk)), r.render_seconds)
    print(f"against the {solution:8s} closed form: Y expected {spectral_sphere.expected_xyz(solution=solution)[1]:.4f},"
          f" measured {y_measured:.4f}; worst channel z = {res.z:+.1f} -> {'pass' if res.passed else 'rejected'}")

# %% [markdown]
# The same scene with an RGB film — the spectra reduced to linear sRGB first, as an RGB renderer would — is
# not wrong by a rounding error either: the gate reports this row (`gate.rgb_vs_spectral`) beside its checks,
# for the emission E (constant 1) and D65.

# %%
for row in gate.rgb_vs_spectral(seed=3, spp=spp(4096, 1024)):
    print(f"{row['scene']:34s} Y exact {row['Y_exact']:.3f}: spectral film {100 * row['rel_Y_spectral']:+.2f} %, "
          f"RGB film {100 * row['rel_Y_rgb']:+.1f} %; chromaticity y exact {row['xy_exact'][1]:.3f}, "
          f"RGB film {row['xy_rgb'][1]:.3f}")

# %% [markdown]
# ## The ColorChecker in a D65 furnace: ΔE2000 against colour-science
#
# `analytic_cases/colorchecker_furnace.py`: each patch is a Lambertian convex sphere in an environment of
# spectral radiance D65, seen by an orthographic camera inside its silhouette. A convex object does not see
# itself, so every pixel is $\rho(\lambda)\,\mathrm{D65}(\lambda)$ after one bounce; the gate tests the render's
# XYZ against that exact integral (z-tests on X, Y, Z), and computes ΔE2000 (`colour.delta_E`) between the
# render's CIELAB and colour-science's. The bound a ΔE must stay under is set by the noise:
# $\sum_c \Delta E(\text{ref}, \text{ref} + z\sigma_c e_c)$ — how far a $z$-sigma error in each channel moves
# the colour, $z$ the test's threshold — plus the fixed gap between colour-science's ASTM E308 tables and the
# exact integral (the thin bars). More samples shrink the bound as $1/\sqrt{N}$; the observed ΔE shrinks with
# it.

# %%
n_cc = spp(4096, 256)
level = sidak_level(1e-3, 24 * gate.tests_per_check(gate.Check("", "colorchecker_furnace", {}, "f32", 0)))
de, bound, gap, passed, rendered = [], [], [], [], []
for i in range(24):
    chk = gate.Check(f"colorchecker_{i:02d}", "colorchecker_furnace", {"patch": i}, "f32", n_cc)
    rc = render(colorchecker_furnace.scene(patch=i), n_cc, seed=100 + i)
    res = gate.judge(chk, rc.moments, level, rc.render_seconds)
    de.append(res.extra["delta_e"])
    bound.append(res.extra["delta_e_bound"])
    gap.append(res.extra["delta_e_method_gap"])
    passed.append(res.passed)
    rendered.append(spectra.xyz_to_linear_srgb(rc.moments.image_mean()[0][:3]))

fig, axs = plt.subplots(1, 2, figsize=(14, 3.8), gridspec_kw={"width_ratios": [2.2, 1]})
x = np.arange(24)
axs[0].bar(x, de, color=display_srgb(swatches), edgecolor="k", lw=0.5, label="ΔE2000 of the render")
axs[0].bar(x, gap, width=0.25, color="k", label="method gap (ASTM E308 vs exact)")
axs[0].plot(x, bound, "r_", ms=14, mew=2, label="bound set by the noise")
axs[0].set_xticks(x)
axs[0].set_xticklabels([f"{i}" for i in x], fontsize=7)
axs[0].set_xlabel("patch")
axs[0].set_ylabel("ΔE2000")
axs[0].set_yscale("log")
axs[0].set_title(f"{n_cc} samples per pixel, 8 × 8 pixels; {sum(passed)} of 24 patches pass", fontsize=9)
axs[0].set_ylim(1e-3, 1e3)
axs[0].legend(fontsize=8, ncol=3, loc="upper center")
pair = np.zeros((4, 12, 3))
pair[:, 0::2] = np.array([spectra.xyz_to_linear_srgb(colorchecker_furnace.reference(i)[0])
                          for i in range(24)]).reshape(4, 6, 3)
pair[:, 1::2] = np.array(rendered).reshape(4, 6, 3)
axs[1].imshow(display_srgb(pair))
for xv in np.arange(1.5, 11, 2):
    axs[1].axvline(xv, color="w", lw=3)
for yv in np.arange(0.5, 3, 1):
    axs[1].axhline(yv, color="w", lw=3)
axs[1].set_title("each pair: colour-science (left), render (right)", fontsize=9)
axs[1].axis("off")
fig.tight_layout()
show(fig, "colorchecker_delta_e")
print(f"patches passing the gate's tests and their ΔE bound: {sum(passed)} of 24")
print(f"largest ΔE2000 {max(de):.3f} (patch {int(np.argmax(de))}); largest ΔE/bound {max(np.divide(de, bound)):.2f}; "
      f"method gap ≤ {max(gap):.3f}")

# %% [markdown]
# ## Time: a pixel is an average over the shutter
#
# A camera with a shutter $[t_0, t_1]$ (`Camera.shutter`) gives each sample one time $t$, uniform over it, and a
# whole path lives at that time — light transport is instantaneous at the scale of a shutter — so its
# intersections, its NEE samples of emitters and the radiance they emit are all taken at $t$. A pixel is then a
# box filter in space and in time, the time average of the still images:
#
# $$I = \frac{1}{t_1 - t_0} \int_{t_0}^{t_1} \frac{1}{|P|} \int_P L(x, t)\, dx\, dt ,$$
#
# and $I$ is the still image at $t_0$ when $t_1 = t_0$. Shapes move by keyframes (`reference_renderer/motion.py`:
# $x_\text{world} = R(t)(x - \text{pivot}) + \text{pivot} + T(t)$, $T$ interpolated linearly, $R$ by quaternion
# slerp, the pose held before the first and after the last key), and an emitter may be modulated in time,
# $L_e(t) = L_0\,(1 + a \sin(2\pi t/P + \varphi))$ (`Emission.modulation`).
#
# ### Motion blur against the trapezoid profile
#
# `analytic_cases/moving_box.py`: an orthographic camera looks down at an emitting rectangle ($L_\text{box} = 3$,
# albedo 0) over a uniform background ($L_\text{env} = 1$); while the shutter $[0, 1]$ is open the box moves by
# $D = 1.1$ along $x$, linearly in $t$. A ray sees the box or the background, so a pixel expects
# $L_\text{env} + (L_\text{box} - L_\text{env})\,\bar c$, where $\bar c$ is the time average of the fraction of
# the pixel that the box covers. Along the motion that fraction is a trapezoid in the box's shift $s$ (zero, rising
# with slope 1 while the box's edge crosses the pixel, flat, falling back), and $s$ is linear in $t$, so
# $\bar c$ is the mean of a piecewise-linear function: exact by the trapezoid rule between its kinks
# (`moving_box.expected`). The camera's up vector is $+x$: the motion runs along the image's columns (upwards),
# and the gate's tiles of consecutive pixels, whole rows, resolve the profile along it. Left: the render.
# Middle: one column of pixels against the closed form, with the still profiles at a few times (thin) — the blur
# is their time average. Right: the z of each image row against the closed form.

# %%
mb = moving_box.params()
W_mb, h_mb = mb["width"], mb["view"] / mb["width"]
x_rows = mb["view"] / 2 - (np.arange(W_mb) + 0.5) * h_mb  # world x at the centre of each image row
col = W_mb // 2  # the column at world y ∈ [−h, 0], inside the box's extent in y
level_time = sidak_level(1e-3, gate.tests_per_check(gate.Check("", "moving_box", {}, "f32", 0)))


def judged(label, case, params, result):
    chk = gate.Check(label, case, params, "f32", result.spp)
    return gate.judge(chk, result.moments, level_time, result.render_seconds)


def pixel_line(result, column):
    """A column of G against the rows, with twice its standard error."""
    return result.moments.mean[:, column, 1], 2 * np.sqrt(result.moments.variance_of_mean[:, column, 1])


n_mb = spp(16384, 1024)
r_blur = render(moving_box.scene(), n_mb, seed=20)
res_blur = judged("moving_box", "moving_box", {}, r_blur)
exp_blur = moving_box.expected()[..., 1]

fig, axs = plt.subplots(1, 3, figsize=(15, 3.8), gridspec_kw={"width_ratios": [1, 1.6, 1.1]})
im = axs[0].imshow(r_blur.moments.mean[..., 1], cmap="gray", vmin=1, vmax=3)
axs[0].axvline(col, color="C1", lw=1, ls=":")
axs[0].set_title(f"moving_box, shutter [0, 1], {n_mb} spp (dotted: the column)", fontsize=9)
fig.colorbar(im, ax=axs[0], fraction=0.046)
for t in np.linspace(0, 1, 5):
    axs[1].plot(x_rows, moving_box.expected(t0=t, t1=t)[:, col, 1], "-", color="0.7", lw=0.8)
times = np.linspace(0, 1, 201)
axs[1].plot(x_rows, exp_blur[:, col], "k-", lw=2.5, alpha=0.35, label="closed form (exact trapezoid average)")
axs[1].plot(x_rows, np.mean([moving_box.expected(t0=t, t1=t)[:, col, 1] for t in times], axis=0), "C3--", lw=1,
            label="mean of 201 still images")
m_col, e_col = pixel_line(r_blur, col)
axs[1].errorbar(x_rows, m_col, yerr=e_col, fmt="o", ms=3, color="C0", label="render ± 2 s.e.")
axs[1].set_xlabel("world x of the pixel (the motion's direction)")
axs[1].set_ylabel("radiance")
axs[1].set_title("thin: the still box at t = 0, ¼, ½, ¾, 1", fontsize=9)
axs[1].legend(fontsize=7)
var_rows = r_blur.moments.variance_of_mean[..., 1].sum(1)
seen = var_rows > 0  # rows the box never reaches are the background exactly: no noise, nothing to test
z_rows = (r_blur.moments.mean[seen, :, 1] - exp_blur[seen]).sum(1) / np.sqrt(var_rows[seen])
axs[2].bar(x_rows[seen], z_rows, width=0.8 * h_mb, color="C0")
axs[2].axhline(0, color="k", lw=0.5)
axs[2].set_xlabel("world x of the row")
axs[2].set_ylabel("z of the row's sum")
axs[2].set_ylim(-4, 4)
axs[2].set_title(f"{seen.sum()} rows the box crosses: mean z {z_rows.mean():+.2f}, s.d. {z_rows.std():.2f} "
                 "(expected 0 and 1)", fontsize=9)
fig.tight_layout()
show(fig, "motion_blur")


def verdict(res):
    return (f"image mean expected {res.expected_mean:.4f}, measured {res.measured_mean:.4f}, z = {res.z:+.1f}; "
            f"{res.pixel_tests} tiles, worst |z| {res.worst_pixel_z:.1f} -> {'pass' if res.passed else 'rejected'}")


print("motion blur, shutter [0, 1]:", verdict(res_blur))

# %% [markdown]
# ### A zero-length shutter, and very fast motion
#
# With $t_1 = t_0$ every sample has the time $t_0$: the render must be the still image of the box where the
# motion has put it, $s = D t_0$. Beside it, the same rectangle written at that place with no motion at all (and
# so no time code compiled): rendered with the same seed, the two images agree pixel for pixel, up to the
# floating-point order of the moving box's object-space geometry at its edges. Then very fast motion: a box
# 0.3 wide moved by $D = 20$ during the shutter crosses 320 pixels per shutter, each pixel sees it for under
# 2 % of the time, and the image is a faint uniform streak, $1 + 2 \cdot 0.3/20 = 1.03$ where the box
# passes fully — again the exact average.

# %%
t_zero = 0.37
zero = {"t0": t_zero, "t1": t_zero}
r_zero = render(moving_box.scene(**zero), n_mb, seed=21)
s_zero = mb["D"] * (t_zero - mb["k0"]) / (mb["k1"] - mb["k0"])
still = moving_box.scene(a=mb["a"] + s_zero, b=mb["b"] + s_zero, **zero)
still.shapes[0].motion = None  # the rectangle at rest where the motion has put it at t0
still.validate()
r_still = render(still, n_mb, seed=21)
res_zero = judged("moving_box_zero_shutter", "moving_box", zero, r_zero)
res_still = judged("still", "moving_box", zero, r_still)  # same closed form: the still box at s(t0)
same = int(np.sum(r_zero.moments.mean[..., 1] == r_still.moments.mean[..., 1]))
largest = float(np.max(np.abs(r_zero.moments.mean[..., 1] - r_still.moments.mean[..., 1])))

fast = {"D": 20.0, "a": -10.5, "b": -10.2}
r_fast = render(moving_box.scene(**fast), n_mb, seed=22)
res_fast = judged("moving_box_fast", "moving_box", fast, r_fast)

fig, axs = plt.subplots(1, 3, figsize=(15, 3.8), gridspec_kw={"width_ratios": [1.5, 1, 1.5]})
axs[0].plot(x_rows, moving_box.expected(**zero)[:, col, 1], "k-", lw=1, label=f"closed form, still at t = {t_zero}")
m_col, e_col = pixel_line(r_zero, col)
axs[0].errorbar(x_rows, m_col, yerr=e_col, fmt="o", ms=4, mfc="none", color="C0",
                label="moving box, zero-length shutter ± 2 s.e.")
axs[0].plot(x_rows, r_still.moments.mean[:, col, 1], "x", ms=5, color="C1", label="still rectangle, same seed")
axs[0].set_xlabel("world x of the pixel")
axs[0].set_ylabel("radiance")
axs[0].set_title(f"{same} of {r_zero.moments.mean[..., 1].size} pixels identical, largest difference "
                 f"{largest:.1g}", fontsize=9)
axs[0].legend(fontsize=7)
im = axs[1].imshow(r_fast.moments.mean[..., 1], cmap="gray", vmin=0.95, vmax=1.1)
fig.colorbar(im, ax=axs[1], fraction=0.046)
axs[1].set_title(f"D = {fast['D']:g}: 320 pixels per shutter", fontsize=9)
exp_fast = moving_box.expected(**fast)[..., 1]
axs[2].plot(x_rows, exp_fast[:, col], "k-", lw=1, label="closed form")
m_col, e_col = pixel_line(r_fast, col)
axs[2].errorbar(x_rows, m_col, yerr=e_col, fmt="o", ms=3, color="C0", label="render ± 2 s.e.")
axs[2].set_xlabel("world x of the pixel")
axs[2].set_ylabel("radiance")
axs[2].set_title("very fast motion: a uniform streak", fontsize=9)
axs[2].legend(fontsize=7)
fig.tight_layout()
show(fig, "zero_shutter_and_fast_motion")

time_flags = lambda r: [o[2:] for o in r.build.options if o in ("-DTIME", "-DMOTION", "-DEMIT_TIME")]  # noqa: E731
print(f"time code compiled: moving box {time_flags(r_zero)}, still rectangle {time_flags(r_still)}")
ok_zero = res_zero.passed and res_still.passed and same >= 0.99 * r_zero.moments.mean[..., 1].size
print(f"zero-length shutter at t = {t_zero}: z = {res_zero.z:+.1f} (the still rectangle {res_still.z:+.1f}); "
      f"{same} of {r_zero.moments.mean[..., 1].size} pixels identical to the still render -> "
      f"{'pass' if ok_zero else 'rejected'}")
print("very fast motion, D = 20:", verdict(res_fast))

# %% [markdown]
# ### L_e(t) in the interior sphere: the shutter average of the closed form
#
# `analytic_cases/time_emission.py`: the interior sphere (ρ = 0.8, NEE, camera at the centre) with
# $L_e(t) = L_0\,(1 + \sin(2\pi t/P + \varphi))$, $P = 2$, $\varphi = 0.7$, which also translates by 0.4 R and
# turns by 60° while the shutter is open — so intersections and NEE must both be taken at the path's time. At a
# fixed $t$ the scene is the interior sphere, $L(t) = L_e(t)/(1 - \rho)$ whatever the sphere's pose, and a pixel
# expects its shutter average
#
# $$I(t_0, t_1) = \frac{L_0}{1 - \rho}\Big[1 + \frac{P\,(\cos(2\pi t_0/P + \varphi) - \cos(2\pi t_1/P
# + \varphi))}{2\pi\,(t_1 - t_0)}\Big]$$
#
# (`Modulation.shutter_mean`), $L(t_0)$ for a zero-length shutter, and $L_0/(1 - \rho)$ over a whole number of
# periods. Below: $I(0, t_1)$ against the shutter's length $t_1$, the instantaneous $L(t)$ beside it, and renders
# at a few shutter lengths.

# %%
te = time_emission.params()
n_te = spp(16384, 1024)
shutters = [0.0, 0.3, 0.8, 1.4, 2.0, 3.0]
level_te = sidak_level(1e-3, len(shutters) * gate.tests_per_check(gate.Check("", "time_emission", {}, "f32", 0)))
te_res, te_mean, te_err = [], [], []
for i, t1 in enumerate(shutters):
    o = {"t1": t1, "width": 8}
    rt = render(time_emission.scene(**o), n_te, seed=30 + i)
    te_res.append(gate.judge(gate.Check(f"time_emission_t1={t1}", "time_emission", o, "f32", rt.spp), rt.moments,
                             level_te, rt.render_seconds))
    m, se = rt.moments.image_mean()
    te_mean.append(m[1])
    te_err.append(2 * se[1])

tt = np.linspace(0, 4, 401)
modulation = time_emission.scene().shapes[0].emission.modulation
L_inf = te["L0"] / (1 - te["rho"])
fig, ax = plt.subplots(figsize=(9, 3.8))
ax.plot(tt, L_inf * modulation.factor(tt), color="0.6", lw=1, ls=":", label="L(t) = L_e(t)/(1 − ρ), instantaneous")
ax.plot(tt, [time_emission.expected(t1=float(t), width=1)[0, 0, 1] for t in tt], "k-", lw=1,
        label="I(0, t₁): its average over the shutter [0, t₁]")
ax.axhline(L_inf, color="C3", ls="--", lw=0.8, label="L₀/(1 − ρ): whole periods")
ax.errorbar(shutters, te_mean, yerr=te_err, fmt="o", ms=5, color="C0", label=f"render, 8 × 8 × {n_te} ± 2 s.e.")
ax.set_xlabel("shutter close t₁ (open at t₀ = 0)")
ax.set_ylabel("pixel radiance")
ax.set_title(f"ρ = {te['rho']}, P = {te['period']:g}, φ = {te['phase']}; the sphere moves and turns during the "
             "shutter", fontsize=9)
ax.legend(fontsize=7)
show(fig, "time_emission")

n_pass = sum(r.passed for r in te_res)
print(f"L_e(t) in the moving interior sphere: {n_pass} of {len(shutters)} shutter lengths pass, worst |z| "
      f"{max(abs(r.z) for r in te_res):.1f} -> {'pass' if n_pass == len(shutters) else 'rejected'}")
