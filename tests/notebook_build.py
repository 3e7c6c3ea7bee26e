"""notebooks/build.py loaded as a module for the notebook tests (it is a script beside the notebooks, not a
package module), after skipping where the test extra's notebook packages are missing."""

import importlib.util
from pathlib import Path

import pytest

for _name in ("jupytext", "nbclient", "ipykernel"):
    pytest.importorskip(_name, reason="the notebook tests need the test extra: pip install -e '.[test]'")

HERE = Path(__file__).parents[1] / "notebooks"
_spec = importlib.util.spec_from_file_location("notebooks_build", HERE / "build.py")
build = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(build)
