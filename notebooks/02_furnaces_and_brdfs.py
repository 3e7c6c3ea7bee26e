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
# # 2. Furnace tests and BRDF properties
#
# A furnace test puts an object in a constant environment $L_\text{env}$. A convex object cannot see itself,
# so its light has scattered once: at a point whose normal makes cosine $\mu$ with the view, the radiance is
# $a(\mu)\,L_\text{env}$, with $a(\mu) = \int f_r(\omega_i, \omega_o) \cos\theta_i \, d\omega_i$ the directional
# albedo. A white Lambertian sphere ($a \equiv 1$) must vanish; anything else shows up as a silhouette.
#
# The BSDFs themselves are tested through the probe (`brdfs.probe.Probe`), which runs the very OpenCL code the
# tracer runs on arrays of directions: albedo against its closed form or float64 quadrature, a χ² test of the
# sampling routine against its pdf, reciprocity. Set `FREDHOLM_NOTEBOOK_SCALE` (default 1) to scale the sample
# counts; the test suite runs this at 0.05.

# %%
import os

import matplotlib

if not os.environ.get("DISPLAY") and "MPLBACKEND" not in os.environ:
    matplotlib.use("Agg")  # headless: draw to files, not windows
import matplotlib.pyplot as plt
import numpy as np

from analytic_cases import bsdf_furnace, convex_furnace
from brdfs import mutants, properties as P
from brdfs.probe import Probe
from fredholm.stats import ROUNDING
from reference_renderer.render import render

SCALE = float(os.environ.get("FREDHOLM_NOTEBOOK_SCALE", "1"))
OUT = os.environ.get("FREDHOLM_NOTEBOOK_OUT")  # a directory: figures are also saved there


def widgets():
    """ipywidgets in a live Jupyter kernel, else None (a script, or a batch run with FREDHOLM_NOTEBOOK_STATIC=1:
    no widget front end there, so the slider's figure is drawn once, static)."""
    if os.environ.get("FREDHOLM_NOTEBOOK_STATIC") == "1":
        return None
    try:
        import ipywidgets
        from IPython import get_ipython
    except ImportError:
        return None
    ip = get_ipython()
    return ipywidgets if ip is not None and "IPKernelApp" in ip.config else None


def count(n, least=1000):
    """A sample count scaled by the notebook's size knob."""
    return max(least, int(n * SCALE))


def show(fig, name):
    if OUT:
        fig.savefig(os.path.join(OUT, name + ".png"), dpi=90, bbox_inches="tight")
    plt.show()


# %% [markdown]
# ## The white furnace: the sphere vanishes
#
# `convex_furnace` renders a Lambertian sphere in a constant environment through an orthographic camera. The
# closed form is $L_\text{env}[1 - (1-\rho)c]$ per pixel, $c$ the exact fraction of the pixel the silhouette
# covers. At $\rho = 1$ the image is flat (within noise: next-event estimation and MIS still make the samples
# vary). The last panel is $z = (\hat L - L)/\hat\sigma$ at $\rho = 0.8$ over 4 × 4 tiles, pooled as the gate
# pools pixels (a rim pixel that few samples cover has a skewed, not normal, mean). For a correct renderer it
# is standard-normal noise with no structure; a bias would draw the silhouette. Tiles that see only the
# environment have no variance at all, so σ gets the gate's rounding floor (`fredholm.stats.ROUNDING`).

# %%
fig, axs = plt.subplots(1, 4, figsize=(13, 3.3))
renders = {}
for ax, rho in zip(axs[:3], (0.3, 0.8, 1.0)):
    renders[rho] = r = render(convex_furnace.scene(rho=rho, width=32), count(4096, 1024), seed=1)
    img = r.moments.mean[..., 1]
    ax.imshow(img, vmin=0, vmax=1.6, cmap="gray")
    ax.set_title(f"ρ = {rho}: pixels in [{img.min():.3f}, {img.max():.3f}]", fontsize=8)
    ax.axis("off")


def tiles(a, t=4):
    """Sums over t × t tiles: pooled, a tile's mean is near-normal even where few samples hit the sphere."""
    h, w = a.shape
    return a.reshape(h // t, t, w // t, t).sum(axis=(1, 3))


m = renders[0.8].moments
e = convex_furnace.expected(rho=0.8, width=32)[..., 1]
sigma = np.hypot(np.sqrt(tiles(m.variance_of_mean[..., 1])), ROUNDING["f32"] * tiles(np.abs(e)))
zmap = (tiles(m.mean[..., 1]) - tiles(e)) / sigma
im = axs[3].imshow(zmap, vmin=-4, vmax=4, cmap="RdBu_r")
axs[3].set_title("z per 4×4 tile, ρ = 0.8", fontsize=9)
axs[3].axis("off")
fig.colorbar(im, ax=axs[3], fraction=0.046)
show(fig, "white_furnace")
print(f"ρ = 0.8: mean z {zmap.mean():+.3f}, s.d. of z {zmap.std():.3f} over {zmap.size} tiles (expected 0 and 1)")
white = renders[1.0].moments
se = np.sqrt(white.variance_of_mean[..., 1].sum()) / white.mean[..., 1].size
print(f"ρ = 1: image mean {white.mean[..., 1].mean():.5f} ± {se:.1g} (L_env = {convex_furnace.params()['L_env']})")

# %% [markdown]
# ## Albedo against μ, per model
#
# $\hat a(\mu)$ is the mean of the sampling weights $f\cos\theta_i/p$ from $\omega_o$ at $\cos\theta_o = \mu$,
# with its standard error; the curve is the model's closed form (Lambert: 1; Oren–Nayar: its own formula) or a
# float64 quadrature of its numpy twin (Phong, the microfacet conductors). Energy conservation is $a \le 1$.

# %%
MODELS = [
    ("lambert", {}, "Lambert"),
    ("oren_nayar", {"roughness": 1.0}, "Oren–Nayar σ = 1"),
    ("phong", {"exponent": 20.0}, "Phong n = 20"),
    ("conductor", {"alpha": 0.5, "distribution": 0, "eta": 0.2, "k": 3.0}, "GGX metal α = 0.5"),
    ("conductor", {"alpha": 0.5, "distribution": 1, "eta": 1.5, "k": 0.0}, "Beckmann α = 0.5, η = 1.5"),
]
# the twins' quadratures cost about 0.3 s per point: fewer points when the notebook runs small
mus = np.array([1.0, 0.8, 0.6, 0.4, 0.2, 0.1, 0.03] if SCALE >= 0.5 else [1.0, 0.5, 0.1])
rng = np.random.default_rng(0)
fig, ax = plt.subplots(figsize=(6.5, 4))
probes = {}
for i, (name, kw, label) in enumerate(MODELS):
    probe = probes.setdefault(name, Probe(name))
    rec = probe.record(1.0, **kw)
    params = list(rec[4:4 + len(probe.params)])
    est, err = [], []
    for mu in mus:
        n = count(40000)
        _, w, _, _ = probe.sample(rec, np.tile(P.direction(mu), (n, 1)), rng.random((n, 3)))
        est.append(w[:, 0].mean())
        err.append(2 * w[:, 0].std(ddof=1) / np.sqrt(n))
    known = [float(np.ravel(probe.model.twin.albedo(1.0, params, float(mu)))[0]) for mu in mus]
    ax.plot(mus, known, "-", color=f"C{i}", lw=1, label=label)
    ax.errorbar(mus, est, yerr=err, fmt="o", color=f"C{i}", ms=3)
ax.axhline(1, color="k", ls=":", lw=1)
ax.set_xlabel("μ = cos θ_o")
ax.set_ylabel("directional albedo a(μ)")
ax.set_title("dots: probe estimates ± 2 s.e.; lines: closed form or twin quadrature", fontsize=9)
ax.legend(fontsize=8)
show(fig, "albedo_vs_mu")

# %% [markdown]
# ### Try it: the furnace profile of a microfacet conductor against α
#
# `bsdf_furnace` puts a sphere of one BSDF in the furnace and reads radiance probes at $\mu_j$ from grazing to
# normal incidence; the closed form is $a(\mu_j)L_\text{env}$, $a$ by float64 quadrature of the model's twin
# (error below 1e-6). Here a near-ideal metal (n = 0.01, k = 10: $F = 0.9996$ at normal incidence, dipping
# only towards grazing), so what the profile loses is mostly what the single-scattering microfacet model
# drops: light that would reach a second microfacet is masked away instead (the lost mass of
# `brdfs/conductor.py`). Move α: near α = 0.01 the profile sits at $F$; as α grows the loss grows, to about
# 70 % at normal incidence for α = 1. The dots must follow the curve at every α (lower panel: z per probe,
# within ±3 for a correct renderer). Without a widget front end the figure is drawn once, at α = 0.3.

# %%
def furnace_profile(alpha=0.3, distribution=0):
    p = {"bsdf": "conductor", "alpha": alpha, "distribution": distribution, "eta": 0.01, "k": 10.0,
         "albedo": 1.0, "probes": 16}
    r = render(bsdf_furnace.scene(**p), count(1 << 16, 1 << 12), seed=3)
    mu = bsdf_furnace.mus(bsdf_furnace.params(**p))
    j = slice(0, len(mu))                         # the probes on the sphere (two more see the environment)
    est, se = r.moments.mean[0, j, 1], np.sqrt(r.moments.variance_of_mean[0, j, 1])
    e = bsdf_furnace.expected(**p)[0, j, 1]
    z = (est - e) / np.hypot(se, ROUNDING["f32"] * e)
    name = ("GGX", "Beckmann")[distribution]
    fig, axs = plt.subplots(2, 1, figsize=(6.5, 4.6), sharex=True, gridspec_kw={"height_ratios": [3, 1.2]})
    axs[0].plot(mu, e, "C0-", lw=1, label="a(μ) L_env, twin quadrature")
    axs[0].errorbar(mu, est, yerr=2 * se, fmt="o", color="C3", ms=3, label="probes ± 2 s.e.")
    axs[0].set_ylim(0, 1.05)
    axs[0].set_ylabel("radiance / L_env")
    axs[0].set_title(f"{name} conductor, α = {alpha:g}, n = 0.01, k = 10", fontsize=9)
    axs[0].legend(fontsize=8, loc="lower right")
    axs[1].plot(mu, z, "C3o", ms=3)
    axs[1].axhspan(-3, 3, color="0.9")
    axs[1].set_ylim(-5, 5)
    axs[1].set_xlabel("μ = cos θ_o")
    axs[1].set_ylabel("z")
    fig.tight_layout()
    show(fig, "furnace_profile")
    print(f"{name} conductor, α = {alpha:g}: {len(mu)} probes, max |z| = {np.abs(z).max():.2f}; "
          f"energy lost at μ = 1: {100 * (1 - e[-1]):.2f} %, at μ = {mu[0]:g}: {100 * (1 - e[0]):.2f} %")


w = widgets()
if w is None:
    furnace_profile(0.3, 0)
else:
    w.interact(furnace_profile,
               alpha=w.FloatLogSlider(value=0.3, base=10, min=-2, max=0, step=0.05, description="α",
                                      continuous_update=False),
               distribution=w.Dropdown(options=[("GGX", 0), ("Beckmann", 1)], value=0, description="D"))


# %% [markdown]
# ## χ²: does `sample()` draw from `pdf()`?
#
# The sphere of directions is cut into equal-area cells (`properties.SphereGrid`); the expected count of a
# cell is $N\int_\text{cell} p\,d\omega$ by adaptive float64 Gauss–Legendre quadrature, and Pearson's
# statistic compares it with the counts of $N$ samples. Left: observed/expected per cell for Phong at
# $\mu_o = 0.5$ — noise around 1. Right: the p-values of repeated runs are uniform on $[0, 1]$ for the correct
# code, and pile up at 0 for the catalogue's planted bug "pdf 1 % too large" (`brdfs/mutants.py`), where
# `pdf()` and `sample()` disagree by 1 %.

# %%
wo = P.direction(0.5, 0.3)
good = Probe("phong")
m = mutants.BY_NAME["pdf_1pct_too_large"]
bad = Probe("phong", transforms=mutants.transforms(m))
rec = good.record(1.0, **m.params)
grid = P.SphereGrid.for_lobe([-wo[0], -wo[1], wo[2]], m.width)
g64 = Probe("phong", "f64")
mass = grid.integrate(lambda d: g64.pdf(rec, d, np.broadcast_to(wo, d.shape)))
n = count(200000, 20000)
wi, _, pdf, _ = good.sample(rec, np.tile(wo, (n, 1)), np.random.default_rng(1).random((n, 3)))
obs = np.bincount(grid.cell_of(wi[pdf > 0]), minlength=grid.n_cells)
ratio = np.where(mass * n > 5, obs / np.maximum(mass * n, 1e-300), np.nan).reshape(-1, grid.n_phi)

runs = max(8, int(40 * SCALE))
pv = {"correct": [], "pdf 1 % too large": []}
b64 = Probe("phong", "f64", transforms=mutants.transforms(m))
for s in range(runs):
    pv["correct"].append(P.chi2_sampling(good, rec, wo, n=count(100000, 20000), seed=s, grid=grid,
                                         pdf_probe=g64).p_value)
    pv["pdf 1 % too large"].append(P.chi2_sampling(bad, rec, wo, n=count(100000, 20000), seed=s, grid=grid,
                                                   pdf_probe=b64).p_value)

fig, axs = plt.subplots(1, 2, figsize=(12, 3.6))
im = axs[0].imshow(ratio, aspect="auto", cmap="RdBu_r", vmin=0.7, vmax=1.3)
axs[0].set_xlabel("φ cell")
axs[0].set_ylabel("band (finer near the lobe)")
axs[0].set_title("observed / expected counts, Phong n = 20", fontsize=9)
fig.colorbar(im, ax=axs[0])
axs[1].hist(list(pv.values()), bins=np.linspace(0, 1, 11), label=list(pv.keys()))
axs[1].set_xlabel("χ² p-value")
axs[1].set_ylabel(f"runs (of {runs})")
axs[1].legend(fontsize=8)
show(fig, "chi2")

# %% [markdown]
# ## Reciprocity
#
# Helmholtz reciprocity, $f(\omega_i, \omega_o) = f(\omega_o, \omega_i)$, holds for every physical BRDF. The
# probe evaluates both orders on random direction pairs (differences below 1e-12 are drawn at 1e-12). The
# correct Oren–Nayar is symmetric in its code, so both orders agree to the last bit; the catalogue's
# "non-reciprocal" variant (one cosine where the model takes the larger of the two) differs by order one on
# about half of the pairs.

# %%
m = mutants.BY_NAME["non_reciprocal"]
n = count(20000)
r = np.random.default_rng(2)
wi, wo = P.random_directions(r, n), P.random_directions(r, n)
wi[:, 2], wo[:, 2] = np.abs(wi[:, 2]), np.abs(wo[:, 2])  # both above the surface
fig, ax = plt.subplots(figsize=(6, 3.6))
for label, probe in (("correct", Probe("oren_nayar")),
                     ("non-reciprocal mutant", Probe("oren_nayar", transforms=mutants.transforms(m)))):
    rec = probe.record(1.0, **m.params)
    a, b = probe.eval(rec, wi, wo)[:, 0], probe.eval(rec, wo, wi)[:, 0]
    rel = np.abs(a - b) / np.maximum(np.abs(a), 1e-30)
    ax.hist(np.log10(np.maximum(rel, 1e-12)), bins=60, range=(-12, 1), alpha=0.7, label=label)
ax.set_xlabel("log10 |f(ω_i, ω_o) − f(ω_o, ω_i)| / f")
ax.set_ylabel("direction pairs")
ax.legend(fontsize=8)
show(fig, "reciprocity")
