"""A PNG for each failed χ² sampling test: observed counts, expected counts and standardized residuals
(o − e)/√e on the test's sphere grid (rows: bands of u = (1 − cos θ')/2 about the grid's axis, columns: φ).

`write_failure_plots(results, directory)` is called after the suite's one Holm–Šidák decision; it writes one
file per failed ``chi2_sampling`` result (nothing for a pass), records its path in ``result.detail["plot"]``
and returns the paths. Files are written to a temporary name and renamed, so none is left half written.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np


def _name(r, i) -> str:
    keys = "_".join(f"{k}{v:g}" for k, v in r.params.items() if isinstance(v, (int, float)))
    wo = r.detail.get("wo", [0, 0, 1])
    stem = f"chi2_{r.brdf}_{keys}_wo{wo[2]:+.3f}_{i}"
    return re.sub(r"[^A-Za-z0-9_.+-]", "_", stem) + ".png"


def plot_chi2(r, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = r.cells
    o, e = c["observed"], c["expected"]
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(e > 0, (o - e) / np.sqrt(e), np.where(o > 0, np.inf, 0.0))
    zmax = float(np.nanmax(np.abs(z[np.isfinite(z)]))) if np.isfinite(z).any() else 1.0
    fig, ax = plt.subplots(1, 3, figsize=(13, 4.2), constrained_layout=True)
    vmax = max(float(o.max()), float(e.max()), 1.0)
    ext = [0, 360, len(c["u_edges"]) - 1, 0]
    for a, data, title in ((ax[0], o, "observed counts"), (ax[1], e, "expected counts n∫pdf")):
        im = a.imshow(data, aspect="auto", extent=ext, vmin=0, vmax=vmax, cmap="viridis", interpolation="nearest")
        a.set_title(title)
        fig.colorbar(im, ax=a)
    zz = np.clip(np.where(np.isfinite(z), z, np.sign(z) * zmax), -zmax, zmax)
    im = ax[2].imshow(zz, aspect="auto", extent=ext, vmin=-max(zmax, 1), vmax=max(zmax, 1), cmap="RdBu_r",
                      interpolation="nearest")
    ax[2].set_title("standardized residual (o − e)/√e")
    fig.colorbar(im, ax=ax[2])
    for a in ax:
        a.set_xlabel("φ about the grid axis (degrees)")
        a.set_ylabel("band (u = (1 − cos θ')/2, inner → outer)")
    fig.suptitle(f"{r.brdf} {r.params}  ω_o = {r.detail.get('wo')}  χ² = {r.statistic:.4g}, p = {r.p_value:.3g}; "
                 f"lost: observed {c['lost_observed']:.0f}, expected {c['lost_expected']:.1f}", fontsize=8)
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    fig.savefig(tmp, format="png", dpi=80)
    plt.close(fig)
    os.replace(tmp, path)
    return path


def write_failure_plots(results, directory) -> list[str]:
    d = Path(directory)
    out = []
    for i, r in enumerate(results):
        if r.property == "chi2_sampling" and r.passed is False and r.cells is not None:
            d.mkdir(parents=True, exist_ok=True)
            p = plot_chi2(r, d / _name(r, i))
            r.detail["plot"] = str(p)
            out.append(str(p))
    return out
