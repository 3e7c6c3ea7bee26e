"""EXR files of moments.

Channels: ``R G B`` the per-pixel mean (float32, what any viewer shows), ``var.R var.G var.B`` the unbiased
sample variance s² (float32), ``n.R n.G n.B``, ``nan.R …``, ``inf.R …`` the finite, NaN and Inf sample counts
(uint32), and for an exact round trip the float64 mean and M2 as float32 pairs hi + lo (``fredholm.mean_lo.*``,
``fredholm.m2_hi.*``, ``fredholm.m2_lo.*``): hi = fl32(x), lo = fl32(x − hi), so hi + lo carries about 48
bits. The header attribute ``fredholm`` holds the render's metadata as JSON (deterministic: no timings, so two
renders with one seed give identical files). Files are written to a temporary name and renamed.

Spectral renders (the header's ``fredholm.channels`` lists the moment channels) hold ``X Y Z`` and the spectral
bins in the emissive layout of Fichet, Pacanowski & Wilkie, "An OpenEXR Layout for Spectral Images", JCGT 10(3),
2021: one channel per bin named ``S0.<centre>nm`` with a comma as decimal separator (``S0.383,500000nm``), the
attribute ``spectralLayoutVersion`` = "1.0" and ``emissiveUnits`` = "W.m^-2.sr^-1" (the paper's unit string; the
values are spectral radiance per nm); each of these channels carries the same moment channels as ``R`` does in
an RGB file (``var.X``, ``n.S0.383,500000nm``, …). ``R G B`` are then linear sRGB derived from the mean XYZ
(float32, for viewers). Files without the list are RGB files and read as before.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import OpenEXR

from .errors import InputError
from .files import write_with
from .moments import Moments

CH = ("R", "G", "B")


def _split(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    hi = x.astype(np.float32)
    lo = (x - hi.astype(np.float64)).astype(np.float32)
    return hi, lo


def channel_names(features) -> list[str]:
    """The moment channels of a render with these features: R G B, or X Y Z and the Fichet bin channels."""
    if not getattr(features, "spectral", False):
        return list(CH)
    from .spectra import bin_centers, fichet_channel

    return ["X", "Y", "Z"] + [fichet_channel(c) for c in bin_centers(features.spectral_bins)] \
        if features.spectral_bins else ["X", "Y", "Z"]


def write(path: str | os.PathLike, m: Moments, meta: dict) -> None:
    path = Path(path)
    names = list(meta.get("channels", CH))
    if len(names) != m.mean.shape[-1]:
        raise ValueError(f"{len(names)} channel names for {m.mean.shape[-1]} channels")
    chans: dict[str, np.ndarray] = {}
    mean_hi, mean_lo = _split(m.mean)
    m2_hi, m2_lo = _split(m.m2)
    var = m.variance
    if (m.n > np.iinfo(np.uint32).max).any():
        raise ValueError("sample counts above 2^32 do not fit the EXR's uint32 channels")
    for c, name in enumerate(names):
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
    if names[:3] == ["X", "Y", "Z"]:
        from .spectra import xyz_to_linear_srgb

        rgb = xyz_to_linear_srgb(m.mean[..., :3]).astype(np.float32)
        for c, name in enumerate(CH):
            chans[name] = np.ascontiguousarray(rgb[..., c])
        if len(names) > 3:
            header["spectralLayoutVersion"] = "1.0"
            header["emissiveUnits"] = "W.m^-2.sr^-1"
    write_with(path, lambda tmp: OpenEXR.File(header, chans).write(tmp))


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
    try:
        meta = json.loads(h.get("fredholm", "{}"))
    except (TypeError, ValueError):
        raise InputError(str(path), "its fredholm header is not JSON", "give an EXR written by `fredholm render`")
    names = list(meta.get("channels", CH))
    need = [f"{k}{c}" for k in ("", "n.", "fredholm.mean_lo.", "fredholm.m2_hi.", "fredholm.m2_lo.") for c in names]
    missing = [k for k in need if k not in ch]
    if missing:
        raise InputError(str(path), f"channel {missing[0]} missing", "give an EXR written by `fredholm render`")
    px = lambda k: np.asarray(ch[k].pixels)  # noqa: E731
    stack = lambda pre, dt: np.stack([px(pre + c).astype(dt) for c in names], axis=-1)  # noqa: E731
    mean = stack("", np.float64) + stack("fredholm.mean_lo.", np.float64)
    m2 = stack("fredholm.m2_hi.", np.float64) + stack("fredholm.m2_lo.", np.float64)
    m = Moments(stack("n.", np.uint64), mean, m2, stack("nan.", np.uint64), stack("inf.", np.uint64))
    return m, meta
