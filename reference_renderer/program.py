"""One program builder for every OpenCL program fredholm compiles: the tracer, the BRDF probe, the bench kernels.

A program is a list of pieces (name, text), each headed ``/* ---- name ---- */`` in the assembled source, and
build options. `build` compiles it once per (context, source, options) in this process and keeps the binaries
on disk in the project cache (``cache_dir()/pyopencl``, see device.py), so that a repeated build of the same
source is fast across processes too.

A damaged cache entry (a file a crash, a full disk or a stray write left short or garbled) is found and rebuilt
instead of failing every later run. PoCL serves a garbled or empty ``program.bc`` as a program without kernels and
then aborts the process at exit, and it dlopen()s a garbled kernel library (``*.so``) at the first launch, where
a failure aborts at once; neither can be caught once PoCL has read the file. So the files are checked before
PoCL reads them: after each build fredholm stamps the entries it used (``fredholm.sha1``: the size, time and
SHA-1 of ``program.bc``); at a process's first build every entry's ``program.bc`` is checked against its stamp
(or, unstamped, for LLVM bitcode's magic number), and after each build, before any launch, the entries it used
are checked again with each kernel library for a whole ELF file (`entry_intact`); all of them count as damaged
when the program came out with no kernels. A damaged entry is removed, the program built without it, and one
line on stderr says so.
"""

from __future__ import annotations

import glob
import hashlib
import os
import shutil
import struct
import sys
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
    cache serving a binary built before), and its BuildInfo. Damaged on-disk entries are removed first and the
    program rebuilt without them (see the module's docstring)."""
    global _SCANNED
    key = (id(dev.context), source, tuple(options))
    sha1 = hashlib.sha1(source.encode()).hexdigest()
    t0 = time.perf_counter()
    if key in _PROGRAMS:
        return _PROGRAMS[key], BuildInfo(list(options), time.perf_counter() - t0, True, sha1)
    if not _SCANNED:
        _SCANNED = True
        _remove([e for e in entries() if not entry_intact(e, libraries=False)])
    since = time.time() - 1.0   # file times may lag the clock by a tick
    prg = _build(dev, source, options)
    used = _used_since(since)
    bad = _damaged(prg, used)
    if bad:
        del prg
        _remove(bad)
        prg = _build(dev, source, options)
        used = _used_since(since)
        if _damaged(prg, used):
            raise RuntimeError(f"the OpenCL program has no kernels even built afresh (cache entries {used})")
    for e in used:
        stamp(e)
    _PROGRAMS[key] = prg
    return prg, BuildInfo(list(options), time.perf_counter() - t0, False, sha1)


_SCANNED = False   # whether this process has checked the whole PoCL cache (at its first build)
STAMP = "fredholm.sha1"


def _build(dev: devmod.Device, source: str, options: list[str]):
    import pyopencl as cl

    return cl.Program(dev.context, source).build(options=list(options), cache_dir=str(devmod.cache_dir() / "pyopencl"))


def _remove(bad: list[Path]) -> None:
    for entry in bad:
        shutil.rmtree(entry, ignore_errors=True)
    if bad:
        print(f"fredholm: a damaged kernel cache entry was rebuilt ({', '.join(map(str, bad))})", file=sys.stderr)


def pocl_cache() -> Path | None:
    """PoCL's kernel cache directory (device.py points POCL_CACHE_DIR into the project cache)."""
    d = os.environ.get("POCL_CACHE_DIR")
    return Path(d) if d else None


def entries() -> list[Path]:
    """The program entries of PoCL's cache: ``<cache>/<2 letters>/<hash>/``, each with ``program.bc``, the kernel
    libraries under ``<kernel>/<work-group size>/`` and a ``last_accessed`` file PoCL touches at each use."""
    root = pocl_cache()
    if root is None or not root.is_dir():
        return []
    return sorted(Path(p).parent for p in glob.glob(os.path.join(glob.escape(str(root)), "*", "*", "last_accessed")))


def _used_since(since: float) -> list[Path]:
    """The entries PoCL used (touched their ``last_accessed``) at or after ``since``, a time.time()."""
    out = []
    for e in entries():
        try:
            if (e / "last_accessed").stat().st_mtime >= since:
                out.append(e)
        except OSError:
            continue
    return out


def _damaged(prg, used: list[Path]) -> list[Path]:
    """The entries of ``used`` that are damaged; every one of them when the program came out with no kernels,
    whatever their files say."""
    import pyopencl as cl

    try:
        no_kernels = int(prg.get_info(cl.program_info.NUM_KERNELS)) == 0
    except cl.Error:
        no_kernels = True
    bad = [e for e in used if not entry_intact(e)]
    return used if no_kernels and not bad else bad


BITCODE_MAGIC = (b"BC\xc0\xde", b"\xde\xc0\x17\x0b")   # raw LLVM bitcode, and its wrapper (little-endian)


def _file_id(path: Path) -> tuple[int, int]:
    st = path.stat()
    return st.st_size, st.st_mtime_ns


def _sha1(path: Path) -> str:
    return hashlib.sha1(path.read_bytes()).hexdigest()


def stamp(entry: Path) -> None:
    """Record ``program.bc``'s size, time and SHA-1 in the entry (after a build that used it had kernels)."""
    bc = entry / "program.bc"
    try:
        size, mtime = _file_id(bc)
        path = entry / STAMP
        if path.exists() and path.read_text().split()[:2] == [str(size), str(mtime)]:
            return
        with open(bc, "rb") as f:
            head = f.read(4)
        if head in BITCODE_MAGIC:
            tmp = entry / f".{STAMP}.{os.getpid()}"
            tmp.write_text(f"{size} {mtime} {_sha1(bc)}\n")
            os.replace(tmp, path)
    except OSError:   # PoCL pruned the entry meanwhile, or the cache is read-only: the stamp is only a help
        pass


def entry_intact(entry: Path, libraries: bool = True) -> bool:
    """True when a PoCL cache entry's ``program.bc`` matches its stamp (the same size and time, else the same
    SHA-1), or unstamped is LLVM bitcode, and (with ``libraries``) every kernel library (``*.so``) in it is a
    whole ELF file (`elf_intact`). An entry PoCL is still writing (no ``program.bc`` yet) or removed meanwhile is
    not damaged."""
    try:
        bc = entry / "program.bc"
        if bc.exists():
            with open(bc, "rb") as f:
                if f.read(4) not in BITCODE_MAGIC:
                    return False
            if (entry / STAMP).exists():
                size, mtime, digest = (entry / STAMP).read_text().split()[:3]
                if _file_id(bc) != (int(size), int(mtime)) and _sha1(bc) != digest:
                    return False
        libs = glob.glob(os.path.join(glob.escape(str(entry)), "*", "*", "*.so")) if libraries else []
        return all(elf_intact(Path(so)) for so in libs)
    except FileNotFoundError:
        return True
    except ValueError:    # an unreadable stamp: it says nothing
        return True


def elf_intact(path: Path) -> bool:
    """True when ``path`` starts with an ELF header (64- or 32-bit, either byte order) whose section header
    table ends inside the file: a file cut short or overwritten fails it, the case dlopen() aborts on."""
    with open(path, "rb") as f:
        head = f.read(64)
        size = os.fstat(f.fileno()).st_size
    if len(head) < 52 or head[:4] != b"\x7fELF" or head[4] not in (1, 2) or head[5] not in (1, 2):
        return False
    end = "<" if head[5] == 1 else ">"
    if head[4] == 2:
        if len(head) < 64:
            return False
        shoff, = struct.unpack_from(end + "Q", head, 0x28)
        shentsize, shnum = struct.unpack_from(end + "HH", head, 0x3A)
    else:
        shoff, = struct.unpack_from(end + "I", head, 0x20)
        shentsize, shnum = struct.unpack_from(end + "HH", head, 0x2E)
    return 0 < shoff and shoff + shentsize * shnum <= size
