"""The notebooks run, small, as a reader would run them: each notebooks/*.py (jupytext percent format) as a
script in a fresh process, headless, at FREDHOLM_NOTEBOOK_SCALE = 0.05, saving its figures."""

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).parents[1] / "notebooks").glob("[0-9][0-9]_*.py"))
FIGURES = {"01_fredholm_equation": 3, "02_furnaces_and_brdfs": 4}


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
    assert seconds < 60, seconds
