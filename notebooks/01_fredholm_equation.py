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
# # 1. The rendering equation as a Fredholm equation
#
# The radiance leaving a surface point is what it emits plus what it reflects of the radiance arriving:
#
# $$L(x, \omega_o) = L_e(x, \omega_o) + \int_\Omega f_r(x, \omega_i, \omega_o)\, L(x'(x, \omega_i), -\omega_i)
# \cos\theta_i \, d\omega_i ,$$
#
# a Fredholm integral equation of the second kind, $L = L_e + K L$. When $\|K\| < 1$ it is solved by the
# Neumann series $L = \sum_{k \ge 0} K^k L_e$: the $k$-th term is the light that has scattered $k$ times, which
# is exactly what a path tracer adds up one vertex at a time, and `max_depth` truncates the series.
#
# Inside a sphere with a Lambertian wall of albedo $\rho$ and uniform emission $L_e$, every wall point sees the
# whole wall with a cosine-weighted solid angle that integrates to $\pi$, so $K$ maps a constant $c$ to
# $\rho c$: the series is geometric,
#
# $$L_k = L_e \sum_{j=0}^{k} \rho^j = L_e \frac{1 - \rho^{k+1}}{1 - \rho}, \qquad L_\infty = \frac{L_e}{1-\rho}.$$
#
# This notebook renders that sphere with fredholm's reference tracer and puts the estimates beside the closed
# form (the derivation is in `analytic_cases/interior_sphere.py`). Set `FREDHOLM_NOTEBOOK_SCALE` (default 1)
# to shrink or grow every sample count; the test suite runs it at 0.05.

# %%
import os

import matplotlib

if not os.environ.get("DISPLAY") and "MPLBACKEND" not in os.environ:
    matplotlib.use("Agg")  # headless: draw to files, not windows
import matplotlib.pyplot as plt
import matplotlib.ticker
import numpy as np

from analytic_cases import integrating_sphere, interior_sphere
from fredholm import gate
from reference_renderer.render import render

SCALE = float(os.environ.get("FREDHOLM_NOTEBOOK_SCALE", "1"))
OUT = os.environ.get("FREDHOLM_NOTEBOOK_OUT")  # a directory: figures are also saved there


def widgets():
    """ipywidgets in a live Jupyter kernel, else None (a script, or a batch run with FREDHOLM_NOTEBOOK_STATIC=1:
    no widget front end there, so the sliders' figure is drawn once, static)."""
    if os.environ.get("FREDHOLM_NOTEBOOK_STATIC") == "1":
        return None
    try:
        import ipywidgets
        from IPython import get_ipython
    except ImportError:
        return None
    ip = get_ipython()
    return ipywidgets if ip is not None and "IPKernelApp" in ip.config else None


def spp(n):
    """A sample count scaled by the notebook's size knob (at least 4)."""
    return max(4, int(n * SCALE))


def show(fig, name):
    if OUT:
        fig.savefig(os.path.join(OUT, name + ".png"), dpi=90, bbox_inches="tight")
    plt.show()


# %% [markdown]
# ## Depth truncation: the partial sums of the Neumann series
#
# `max_depth = k` keeps the first $k + 1$ terms ($k$ counts scattering events; 0 is the emission seen
# directly). Without Russian roulette the estimate of each partial sum is unbiased for $L_k$, so the
# rendered points should sit on the curve $L_e(1-\rho^{k+1})/(1-\rho)$ within their error bars.

# %%
depths = np.arange(0, 9)
fig, ax = plt.subplots(figsize=(6, 4))
for rho, colour in ((0.5, "C0"), (0.8, "C1"), (0.95, "C2")):
    est, err = [], []
    for k in depths:
        sc = interior_sphere.scene(rho=rho, max_depth=int(k), rr="off", width=16, height=16)
        r = render(sc, spp(256), seed=int(k))
        m, se = r.moments.image_mean()
        est.append(m[1])
        err.append(2 * se[1])
    ks = np.linspace(0, depths[-1], 200)
    ax.plot(ks, (1 - rho ** (ks + 1)) / (1 - rho), color=colour, lw=1, label=f"closed form, ρ = {rho}")
    ax.axhline(1 / (1 - rho), color=colour, ls=":", lw=1)
    ax.errorbar(depths, est, yerr=err, fmt="o", color=colour, ms=4)
ax.set_xlabel("max_depth k (scattering events)")
ax.set_ylabel("radiance L_k / L_e")
ax.set_title("Partial sums of the Neumann series (dots: renders ± 2 s.e.)")
ax.legend(fontsize=8)
show(fig, "neumann_partial_sums")

# %% [markdown]
# ### Try it: one render against its partial sum
#
# Pick ρ, `max_depth` and the samples per pixel: each change re-renders the 16 × 16 interior sphere and moves
# its point, with its ±2 s.e. bar, on the curve of partial sums. Fewer samples widen the bar, not the distance
# from the curve; a deeper truncation climbs the curve towards $L_\infty$, slowly as ρ → 1. With Russian
# roulette off every path of the plots above carries exactly $\rho^j L_e$ at its $j$-th vertex (cosine sampling
# of a Lambertian wall gives the weight ρ, and every ray lands on the emitting wall): each sample *is* the
# answer and the bars have zero length. Roulette (on by default here; it still estimates $L_k$ without bias)
# kills paths at random and reweights the survivors by $1/\rho$: now the samples scatter. Without a widget front
# end (a script, the HTML pages, the tests) the figure is drawn once, at ρ = 0.8, k = 4.

# %%
def explore(rho=0.8, max_depth=4, samples=256, roulette=True):
    sc = interior_sphere.scene(rho=rho, max_depth=max_depth, rr="throughput" if roulette else "off",
                               width=16, height=16)
    r = render(sc, samples, seed=11)
    m, se = r.moments.image_mean()
    exact = (1 - rho ** (max_depth + 1)) / (1 - rho)   # L_k / L_e
    zk = (m[1] - exact) / se[1] if se[1] > 0 else float("nan")   # no roulette: no noise to measure z by
    fig, axs = plt.subplots(1, 2, figsize=(10, 3.6), gridspec_kw={"width_ratios": [1, 2]})
    im = axs[0].imshow(r.moments.mean[..., 1], cmap="gray", vmin=0, vmax=1 / (1 - rho))
    axs[0].set_title(f"the render: ρ = {rho:g}, k = {max_depth}, {samples} spp", fontsize=9)
    axs[0].axis("off")
    fig.colorbar(im, ax=axs[0], fraction=0.046)
    ks = np.linspace(0, 20, 300)
    axs[1].plot(ks, (1 - rho ** (ks + 1)) / (1 - rho), "C0-", lw=1, label="L_e(1 − ρ^{k+1})/(1 − ρ)")
    axs[1].axhline(1 / (1 - rho), color="C0", ls=":", lw=1, label="L_∞ = L_e/(1 − ρ)")
    axs[1].errorbar([max_depth], [m[1]], yerr=[2 * se[1]], fmt="o", color="C3", ms=5, capsize=3,
                    label=f"image mean ± 2 s.e. (z = {zk:+.2f})")
    axs[1].set_xlabel("max_depth k")
    axs[1].set_ylabel("radiance L_k / L_e")
    axs[1].legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    show(fig, "explore_neumann")
    print(f"ρ = {rho:g}, max_depth = {max_depth}, {samples} spp: L = {m[1]:.4f} ± {se[1]:.4f} "
          f"against L_{max_depth} = {exact:.4f} (z = {zk:+.2f})")


w = widgets()
if w is None:
    explore(0.8, 4, spp(256))
else:
    w.interact(explore,
               rho=w.FloatSlider(value=0.8, min=0.05, max=0.99, step=0.01, description="ρ", continuous_update=False),
               max_depth=w.IntSlider(value=4, min=0, max=20, description="max_depth", continuous_update=False),
               samples=w.SelectionSlider(options=[4, 16, 64, 256, 1024, 4096], value=256, description="spp",
                                         continuous_update=False),
               roulette=w.Checkbox(value=True, description="Russian roulette"))


# %% [markdown]
# ## As ρ → 1
#
# $\|K\| = \rho$, so the series converges ever more slowly: truncating at depth $k$ loses the fraction
# $\rho^{k+1}$ of the answer, and keeping the truncation error below $\varepsilon$ needs
# $k + 1 \ge \ln\varepsilon / \ln\rho \approx \ln(1/\varepsilon)/(1-\rho)$ bounces. A path tracer with Russian
# roulette (unbounded depth, no truncation bias) pays the same price in path length: a path survives each
# bounce with probability about $\rho$, so its mean number of vertices grows like $1/(1-\rho)$, and the
# answer itself, $L_e/(1-\rho)$, diverges at $\rho = 1$ — where the equation has no solution for $L_e > 0$
# (the energy never leaves the sphere).

# %%
rhos = np.array([0.3, 0.5, 0.7, 0.8, 0.9, 0.95, 0.98])
verts, rel_sd, z = [], [], []
for i, rho in enumerate(rhos):
    sc = interior_sphere.scene(rho=float(rho), width=16, height=16)  # roulette, unbounded depth
    r = render(sc, spp(128), seed=100 + i)
    verts.append(r.vertices / (16 * 16 * r.spp))
    m = r.moments
    rel_sd.append(float(np.sqrt(np.mean(m.variance[..., 1])) / interior_sphere.expected_value(rho, 1.0, -1)))
    check = gate.Check(f"rho{rho}", "interior_sphere", {"rho": float(rho), "width": 16, "height": 16}, "f32", r.spp)
    z.append(gate.judge(check, m, level=1e-3, seconds=r.render_seconds).z)

fig, axs = plt.subplots(1, 3, figsize=(13, 3.6))
x = 1 / (1 - rhos)
axs[0].loglog(x, verts, "o-", label="measured")
axs[0].loglog(x, x, "k:", label="1/(1 − ρ)")
axs[0].xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
axs[0].yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
axs[0].set_xlabel("1/(1 − ρ)")
axs[0].set_ylabel("path vertices per sample")
axs[0].legend(fontsize=8)
eps = 1e-3
rr = np.linspace(0.3, 0.999, 200)
axs[1].semilogy(rr, np.log(eps) / np.log(rr), label="k + 1 = ln ε / ln ρ")
axs[1].set_xlabel("ρ")
axs[1].set_ylabel(f"bounces for truncation error {eps:g}")
axs[1].legend(fontsize=8)
axs[2].plot(rhos, rel_sd, "o-")
axs[2].set_xlabel("ρ")
axs[2].set_ylabel("relative s.d. of one sample")
axs[2].set_title("each sample is noisier, too", fontsize=9)
fig.tight_layout()
show(fig, "rho_to_one")
print("z of the image mean against L_e/(1 − ρ):", np.round(z, 2))

# %% [markdown]
# ## The integrating sphere: a port makes the operator smaller
#
# Cut a black port of area fraction $f$ into the wall: light that reaches it is lost, so each bounce keeps
# $\rho(1-f)$ and $L_\text{wall} = L_e / (1 - \rho(1 - f))$ — the classical sphere multiplier
# (`analytic_cases/integrating_sphere.py`). Even at $\rho = 0.99$ a 5 % port bounds the series by
# $1/(1 - 0.99 \cdot 0.95) \approx 16$.

# %%
ports = [0.01, 0.02, 0.05, 0.1, 0.2, 0.4]
fig, ax = plt.subplots(figsize=(6, 3.6))
for rho, colour in ((0.9, "C0"), (0.99, "C3")):
    meas, err = [], []
    for j, f in enumerate(ports):
        p = {"rho": rho, "port": f, "probes": 24}
        r = render(integrating_sphere.scene(**p), spp(2048), seed=200 + j)
        e = integrating_sphere.expected(**p)[..., 1]
        wall = e > 0
        m = r.moments
        meas.append(float(m.mean[..., 1][wall].mean()))
        err.append(float(2 * np.sqrt(m.variance_of_mean[..., 1][wall].sum()) / wall.sum()))
    ff = np.geomspace(ports[0], ports[-1], 100)
    ax.semilogx(ff, 1 / (1 - rho * (1 - ff)), color=colour, lw=1, label=f"L_e/(1 − ρ(1 − f)), ρ = {rho}")
    ax.errorbar(ports, meas, yerr=err, fmt="o", color=colour, ms=4)
ax.set_xlabel("port area fraction f")
ax.set_ylabel("wall radiance / L_e")
ax.legend(fontsize=8)
show(fig, "integrating_sphere")
