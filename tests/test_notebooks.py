"""The notebooks run, small, as a reader would run them: each notebooks/*.py (jupytext percent format) as a
script in a fresh process, headless, at FREDHOLM_NOTEBOOK_SCALE = 0.05, saving its figures."""

import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).parents[1] / "notebooks").glob("[0-9][0-9]_*.py"))
FIGURES = {"01_fredholm_equation": 3, "02_furnaces_and_brdfs": 4, "03_spectral_and_time": 7,
           "04_comparing_renderers": 3}
# what a notebook must print (regular expressions, one line each): its verdicts, read as a reader reads them
PRINTS = {
    "03_spectral_and_time": [r"^against the spectral closed form: .* -> pass$",
                             r"^against the averaged closed form: .* -> rejected$",
                             r"and their ΔE bound: 24 of 24$", r"^motion blur, shutter \[0, 1\]: .* -> pass$",
                             r"^zero-length shutter at t = 0\.37: .* pixels identical to the still render -> pass$",
                             r"^very fast motion, D = 20: .* -> pass$",
                             r"^L_e\(t\) in the moving interior sphere: 6 of 6 shutter lengths pass, .* -> pass$"],
    "04_comparing_renderers": [r"^reference +no bias detected: ", r"^too_bright_1pct +biased: \+",
                               r"^named biased: \['too_bright_1pct'\]$", r"^honest +no bias detected: ",
                               r"^one_percent_bright +biased: \+", r"^no_variance +no bias detected: .*between-pixel",
                               r"^named biased: \['one_percent_bright'\]$"],
}


def test_notebooks_are_found():
    assert [n.stem for n in NOTEBOOKS] == sorted(FIGURES)


@pytest.mark.parametrize("nb", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs_small(nb, tmp_path):
    text = nb.read_text()
    assert "format_name: percent" in text and text.count("\n# %%") >= 4  # cells, and no stored outputs
    env = {**os.environ, "MPLBACKEND": "Agg", "FREDHOLM_NOTEBOOK_SCALE": "0.05", "FREDHOLM_NOTEBOOK_OUT": str(tmp_path),
           "OPENBLAS_NUM_THREADS": "1"}
    t = time.perf_counter()
    p = subprocess.run([sys.executable, str(nb)], capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120)
    seconds = time.perf_counter() - t
    assert p.returncode == 0, p.stderr[-3000:]
    assert len(list(tmp_path.glob("*.png"))) == FIGURES[nb.stem]
    for pattern in PRINTS.get(nb.stem, []):
        assert re.search(pattern, p.stdout, re.M), (pattern, p.stdout[-3000:])
    assert seconds < 60, seconds
