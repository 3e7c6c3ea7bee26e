# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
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
# answer — and the 24 ColorChecker patches in a D65 furnace against colour-science. Set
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

from analytic_cases import colorchecker_furnace, spectral_sphere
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
# every wavelength has the same, bounded weight 470/4 nm (uniform sampling; an importance-sampled λ would
# have a weight that grows where its pdf is small). The four are stratified — one per quarter of the range
# after rotation — so they are better than four independent wavelengths. Left: the four wavelengths against
# $u$ (the dots: one path, $u = 0.3$). Right: the per-sample estimate of $Y$ for a constant spectral radiance 1
# (exact answer 1) with one wavelength (weight 470), four independent ones and the four hero wavelengths.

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
est = {"one λ, weight 470": one, "four independent λ, weight 470/4": four_indep, "four hero λ, weight 470/4": hero}
for label, v in est.items():
    axs[1].hist(v, bins=120, range=(0, 5), histtype="step", density=True, label=f"{label}: s.d. {v.std():.3f}")
axs[1].axvline(1, color="k", ls=":", lw=1)
axs[1].set_xlabel("per-sample estimate of Y (exact: 1)")
axs[1].set_yscale("log")
axs[1].legend(fontsize=7)
show(fig, "hero_wavelengths")

# %% [markdown]
# The tracer does exactly this: a sphere of constant spectral radiance 1 seen directly (`max_depth` 0, albedo
# 0) has $Y = 1$ in every pixel, and the spread of its samples is the hero estimator's spread computed above.

# %%
r = render(spectral_sphere.scene(rho="constant", rho_hi=0.0, max_depth=0, width=16, height=16), spp(4096, 256),
           seed=1)
m, se = r.moments.image_mean()
print(f"rendered Y = {m[1]:.5f} ± {se[1]:.5f} (exact 1); per-sample s.d. of Y: rendered "
      f"{np.sqrt(r.moments.variance[..., 1].mean()):.4f}, hero estimator {hero.std():.4f}, one wavelength "
      f"{one.std():.4f}")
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
# ## Time
#
# The time part follows: motion blur as a time average — a pixel as the average of the image over the shutter
# interval, with objects moving by keyframed transforms and emission varying in time, against their closed
# forms.
