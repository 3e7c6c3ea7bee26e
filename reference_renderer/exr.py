"""EXR files of moments.

Channels: ``R G B`` the per-pixel mean (float32, what any viewer shows), ``var.R var.G var.B`` the unbiased
sample variance s² (float32), ``n.R n.G n.B``, ``nan.R …``, ``inf.R …`` the finite, NaN and Inf sample counts
(uint32), and for an exact round trip the float64 mean and M2 as float32 pairs hi + lo (``fredholm.mean_lo.*``,
``fredholm.m2_hi.*``, ``fredholm.m2_lo.*``): hi = fl32(x), lo = fl32(x − hi), so hi + lo carries about 48
bits. The header attribute ``fredholm`` holds the render's metadata as JSON (deterministic: no timings, so two
renders with one seed give identical files). Files are written to a temporary name and renamed.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np
import OpenEXR

from .errors import InputError
from .moments import Moments

CH = ("R", "G", "B")


def _split(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    hi = x.astype(np.float32)
    lo = (x - hi.astype(np.float64)).astype(np.float32)
    return hi, lo


def write(path: str | os.PathLike, m: Moments, meta: dict) -> None:
    path = Path(path)
    chans: dict[str, np.ndarray] = {}
    mean_hi, mean_lo = _split(m.mean)
    m2_hi, m2_lo = _split(m.m2)
    var = m.variance
    if (m.n > np.iinfo(np.uint32).max).any():
        raise ValueError("sample counts above 2^32 do not fit the EXR's uint32 channels")
    for c, name in enumerate(CH):
        chans[name] = np.ascontiguousarray(mean_hi[..., c])
        chans[f"var.{name}"] = np.ascontiguousarray(var[..., c].astype(np.float32))
        chans[f"n.{name}"] = np.ascontiguousarray(m.n[..., c].astype(np.uint32))
        chans[f"nan.{name}"] = np.ascontiguousarray(m.nan[..., c].astype(np.uint32))
        chans[f"inf.{name}"] = np.ascontiguousarray(m.inf[..., c].astype(np.uint32))
        chans[f"fredholm.mean_lo.{name}"] = np.ascontiguousarray(mean_lo[..., c])
        chans[f"fredholm.m2_hi.{name}"] = np.ascontiguousarray(m2_hi[..., c])
        chans[f"fredholm.m2_lo.{name}"] = np.ascontiguousarray(m2_lo[..., c])
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage,
              "fredholm": json.dumps(meta, sort_keys=True)}
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        OpenEXR.File(header, chans).write(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def read(path: str | os.PathLike) -> tuple[Moments, dict]:
    path = Path(path)
    if not path.is_file():
        raise InputError(str(path), "file not found", "give an EXR written by `fredholm render`")
    try:
        f = OpenEXR.File(str(path), separate_channels=True)
    except Exception as exc:
        raise InputError(str(path), f"not a readable EXR ({exc})", "give an EXR written by `fredholm render`")
    ch = f.channels()
    h = f.header()
    need = [f"{k}{c}" for k in ("", "n.", "fredholm.mean_lo.", "fredholm.m2_hi.", "fredholm.m2_lo.") for c in CH]
    missing = [k for k in need if k not in ch]
    if missing:
        raise InputError(str(path), f"channel {missing[0]} missing", "give an EXR written by `fredholm render`")
    px = lambda k: np.asarray(ch[k].pixels)  # noqa: E731
    stack = lambda pre, dt: np.stack([px(pre + c).astype(dt) for c in CH], axis=-1)  # noqa: E731
    mean = stack("", np.float64) + stack("fredholm.mean_lo.", np.float64)
    m2 = stack("fredholm.m2_hi.", np.float64) + stack("fredholm.m2_lo.", np.float64)
    m = Moments(stack("n.", np.uint64), mean, m2, stack("nan.", np.uint64), stack("inf.", np.uint64))
    meta = json.loads(h.get("fredholm", "{}"))
    return m, meta
