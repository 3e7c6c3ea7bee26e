"""Device choice and description.

PoCL (the CPU) is the default. ``--device`` or ``PYOPENCL_CTX`` selects another OpenCL device: ``pocl``,
``P`` or ``P:D`` (platform and device indices as in PYOPENCL_CTX), or a piece of the device or platform name.
The kernel caches (PoCL's and pyopencl's) live in one project cache dir, ``$FREDHOLM_CACHE_DIR`` or
``~/.cache/fredholm``, so that a repeated build of the same feature set is fast and a CI job can keep them.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from .errors import InputError, PlatformError


def cache_dir() -> Path:
    d = Path(os.environ.get("FREDHOLM_CACHE_DIR") or Path.home() / ".cache" / "fredholm")
    d.mkdir(parents=True, exist_ok=True)
    return d


# PoCL reads its cache location when the platform is first initialised: set it before pyopencl loads it.
os.environ.setdefault("POCL_CACHE_DIR", str(cache_dir() / "pocl"))
os.environ.setdefault("PYOPENCL_NO_CACHE", "0")

import pyopencl as cl  # noqa: E402

NO_PLATFORM_FIX = ("install PoCL with `pip install pocl-binary-distribution` (make check does), "
                   "or a GPU vendor's OpenCL driver, then select it with --device")


@dataclass
class Device:
    context: "cl.Context"
    queue: "cl.CommandQueue"
    device: "cl.Device"

    @property
    def fp64(self) -> bool:
        return "cl_khr_fp64" in self.device.extensions

    def describe(self) -> dict:
        d, p = self.device, self.device.platform
        return {
            "platform": p.name.strip(),
            "platform_version": p.version.strip(),
            "device": d.name.strip(),
            "device_version": d.version.strip(),
            "driver_version": d.driver_version.strip(),
            "compute_units": int(d.max_compute_units),
            "fp64": self.fp64,
        }


_CACHE: dict[str, Device] = {}


def _platforms() -> list:
    try:
        return cl.get_platforms()
    except cl.LogicError:  # CL_PLATFORM_NOT_FOUND_KHR
        return []
    except cl.Error:
        return []


def select_device(spec: str | None = None) -> Device:
    """The OpenCL device named by ``spec`` (or PYOPENCL_CTX, or PoCL); raises PlatformError when none."""
    spec = spec if spec is not None else os.environ.get("PYOPENCL_CTX") or "pocl"
    if spec in _CACHE:
        return _CACHE[spec]
    plats = _platforms()
    if not plats:
        raise PlatformError(f"no OpenCL platform found; {NO_PLATFORM_FIX}")
    chosen = None
    parts = spec.split(":")
    if all(p.isdigit() for p in parts if p) and parts[0].isdigit():
        pi = int(parts[0])
        if pi >= len(plats):
            raise InputError("--device", f"platform {pi} does not exist ({len(plats)} found)",
                             "see `fredholm devices` for the list")
        devs = plats[pi].get_devices()
        di = int(parts[1]) if len(parts) > 1 and parts[1] else 0
        if di >= len(devs):
            raise InputError("--device", f"device {di} does not exist on platform {pi}",
                             "see `fredholm devices` for the list")
        chosen = devs[di]
    else:
        key = "portable computing language" if spec.lower() == "pocl" else spec.lower()
        for p in plats:
            for d in p.get_devices():
                if key in p.name.lower() or key in d.name.lower():
                    chosen = d
                    break
            if chosen is not None:
                break
        if chosen is None:
            if spec.lower() == "pocl":
                raise PlatformError(f"the PoCL OpenCL platform was not found; {NO_PLATFORM_FIX}")
            raise InputError("--device", f"no OpenCL device matches {spec!r}", "see `fredholm devices`")
    ctx = cl.Context([chosen])
    dev = Device(ctx, cl.CommandQueue(ctx), chosen)
    _CACHE[spec] = dev
    return dev


def list_devices() -> list[dict]:
    out = []
    for pi, p in enumerate(_platforms()):
        for di, d in enumerate(p.get_devices()):
            out.append({"id": f"{pi}:{di}", "platform": p.name.strip(), "device": d.name.strip(),
                        "version": d.version.strip(), "fp64": "cl_khr_fp64" in d.extensions})
    return out
