"""One program builder for every OpenCL program fredholm compiles: the tracer, the BRDF probe, the bench kernels.

A program is a list of pieces (name, text), each headed ``/* ---- name ---- */`` in the assembled source, and
build options. `build` compiles it once per (context, source, options) in this process and keeps the binaries
on disk in the project cache (``cache_dir()/pyopencl``, see device.py), so that a repeated build of the same
source is fast across processes too.
"""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass
from pathlib import Path

from . import device as devmod

KERNELS = Path(__file__).resolve().parent / "kernels"
_PROGRAMS: dict[tuple, object] = {}


@dataclass
class BuildInfo:
    options: list[str]
    seconds: float
    cached: bool
    source_sha1: str


def piece(path: Path) -> tuple[str, str]:
    """A source file as a program piece."""
    return path.name, path.read_text()


def assemble(pieces: list[tuple[str, str]]) -> str:
    return "\n".join(f"/* ---- {name} ---- */\n" + text for name, text in pieces)


def build(dev: devmod.Device, source: str, options: list[str]):
    """The compiled program of ``source`` with ``options`` (from the in-process cache, else built, the on-disk
    cache serving a binary built before), and its BuildInfo."""
    import pyopencl as cl

    key = (id(dev.context), source, tuple(options))
    sha1 = hashlib.sha1(source.encode()).hexdigest()
    t0 = time.perf_counter()
    if key in _PROGRAMS:
        return _PROGRAMS[key], BuildInfo(list(options), time.perf_counter() - t0, True, sha1)
    prg = cl.Program(dev.context, source).build(options=list(options), cache_dir=str(devmod.cache_dir() / "pyopencl"))
    _PROGRAMS[key] = prg
    return prg, BuildInfo(list(options), time.perf_counter() - t0, False, sha1)
