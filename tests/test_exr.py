import os

import numpy as np
import pytest

from reference_renderer import exr
from reference_renderer.errors import InputError
from reference_renderer.moments import Moments


def _moments(seed=0):
    rng = np.random.default_rng(seed)
    sh = (5, 7, 3)
    return Moments(rng.integers(2, 1000, sh).astype(np.uint64), rng.normal(3, 1, sh) * np.pi,
                   rng.random(sh) * 1e3 / 7, rng.integers(0, 3, sh).astype(np.uint64),
                   rng.integers(0, 2, sh).astype(np.uint64))


def test_round_trip(tmp_path):
    m = _moments()
    p = tmp_path / "a.exr"
    exr.write(p, m, {"scene": "x", "batches": [{"seed": 1, "samples": [0, 4]}]})
    r, meta = exr.read(p)
    assert meta["scene"] == "x"
    for k in ("n", "nan", "inf"):
        assert np.array_equal(getattr(r, k), getattr(m, k))
    # mean and M2 travel as float32 hi + lo pairs: ~48 bits
    assert np.allclose(r.mean, m.mean, rtol=2 ** -44, atol=0)
    assert np.allclose(r.m2, m.m2, rtol=2 ** -44, atol=0)
    assert [f for f in os.listdir(tmp_path)] == ["a.exr"]  # no temporary left


def test_viewer_channels(tmp_path):
    import OpenEXR

    m = _moments(1)
    exr.write(tmp_path / "b.exr", m, {})
    ch = OpenEXR.File(str(tmp_path / "b.exr"), separate_channels=True).channels()
    assert np.allclose(ch["G"].pixels, m.mean[..., 1], rtol=1e-7)
    assert np.allclose(ch["var.B"].pixels, m.variance[..., 2], rtol=1e-6)
    assert ch["n.R"].pixels.dtype == np.uint32


def test_read_rejects_foreign_files(tmp_path):
    bad = tmp_path / "bad.exr"
    bad.write_bytes(b"not an exr")
    with pytest.raises(InputError):
        exr.read(bad)
