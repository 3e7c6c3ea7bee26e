"""A damaged kernel cache entry is rebuilt, not fatal: with a cached PoCL file overwritten with garbage or cut to
zero bytes, `fredholm render` exits 0, says so in one line, writes its image, and the next run is silent.

Without the check PoCL serves a damaged ``program.bc`` as a program without kernels (clCreateKernel:
INVALID_KERNEL_NAME, and for garbage an abort at exit, 134) and dlopen()s a damaged kernel library at the first
launch, aborting (134), on every later run. The CLI tests render convex_furnace at 8x8, 4 spp, in a kernel cache
of their own: one cold build for the module, then one rebuild and two runs per test, about 4 s of CPU each; the
kernel-library cases are marked slow. The checks of a cache entry's files are tested on files written here (no OpenCL).
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from reference_renderer import program

LINE = "fredholm: a damaged kernel cache entry was rebuilt"
RENDER = ["render", "convex_furnace", "--spp", "4", "--width", "8"]


def _render(cache: Path, out: Path):
    env = {k: v for k, v in os.environ.items() if k != "POCL_CACHE_DIR"}   # device.py derives it from the cache
    env.update(FREDHOLM_CACHE_DIR=str(cache), OPENBLAS_NUM_THREADS="1")
    return subprocess.run([sys.executable, "-m", "fredholm", *RENDER, "--out", str(out)], capture_output=True,
                          text=True, env=env, timeout=600, cwd=out.parent)


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> Path:
    """A kernel cache holding convex_furnace's program and its kernel library, stamped."""
    cache = tmp_path_factory.mktemp("cache") / "c"
    r = _render(cache, tmp_path_factory.mktemp("img") / "a.exr")
    assert r.returncode == 0 and LINE not in r.stderr, r.stderr
    (entry,) = [p.parent for p in (cache / "pocl").glob("*/*/program.bc")]
    assert (entry / program.STAMP).is_file() and list(entry.rglob("*.so"))
    return cache


def _damage(path: Path, how: str) -> None:
    size = path.stat().st_size
    path.write_bytes(os.urandom(size) if how == "garbage" else b"")


@pytest.mark.parametrize("target", [
    "program.bc",
    pytest.param("*.so", marks=pytest.mark.slow),    # dlopen() aborts on it at the first launch
])
@pytest.mark.parametrize("how", ["garbage", "zero bytes"])
def test_damaged_entry_is_rebuilt(built, tmp_path, target, how):
    cache = tmp_path / "cache"
    shutil.copytree(built, cache)   # file times kept: the stamps still match
    (entry,) = [p.parent for p in (cache / "pocl").glob("*/*/program.bc")]
    (victim,) = entry.rglob(target)
    _damage(victim, how)
    out = tmp_path / "a.exr"
    r = _render(cache, out)
    assert r.returncode == 0, r.stderr
    assert r.stderr.splitlines() == [f"{LINE} ({entry})"], r.stderr
    assert out.is_file() and "4 spp" in r.stdout
    out.unlink()
    r = _render(cache, out)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    assert out.is_file()


# ---------------------------------------------------------------------------------------------------------------
# the checks of an entry's files

ELF64 = bytes.fromhex("7f454c46020101") + bytes(57)


def _elf(path: Path, shoff: int, shnum: int, size: int) -> Path:
    head = bytearray(ELF64)
    head[0x28:0x30] = shoff.to_bytes(8, "little")
    head[0x3A:0x3C] = (64).to_bytes(2, "little")
    head[0x3C:0x3E] = shnum.to_bytes(2, "little")
    path.write_bytes(bytes(head) + bytes(size - len(head)))
    return path


def test_elf_intact(tmp_path):
    assert program.elf_intact(_elf(tmp_path / "whole.so", 1000, 10, 1640))
    assert not program.elf_intact(_elf(tmp_path / "cut.so", 1000, 10, 1639))   # the section table runs past the end
    (tmp_path / "empty.so").write_bytes(b"")
    (tmp_path / "junk.so").write_bytes(os.urandom(4096))
    assert not program.elf_intact(tmp_path / "empty.so") and not program.elf_intact(tmp_path / "junk.so")


def test_entry_intact_against_its_stamp(tmp_path):
    e = tmp_path / "PA" / "HASH"
    e.mkdir(parents=True)
    bc = e / "program.bc"
    bc.write_bytes(b"BC\xc0\xde" + os.urandom(1000))
    (e / "last_accessed").write_bytes(b"")
    assert program.entry_intact(e)            # unstamped: the magic number only
    program.stamp(e)
    assert program.entry_intact(e)
    data = bc.read_bytes()
    bc.write_bytes(data[:4] + os.urandom(len(data) - 4))   # the magic kept, the rest garbled
    assert not program.entry_intact(e)
    bc.write_bytes(data)                      # the same bytes rewritten (a new time): intact
    assert program.entry_intact(e)
    bc.write_bytes(data[: len(data) // 2])
    assert not program.entry_intact(e)
    bc.write_bytes(b"")
    assert not program.entry_intact(e)
    bc.write_bytes(data)
    lib = e / "render" / "32-1-1-goffs0-smallgrid"
    lib.mkdir(parents=True)
    _elf(lib / "render.so", 1000, 10, 1640)
    assert program.entry_intact(e)
    _elf(lib / "render.so", 1000, 10, 1200)
    assert not program.entry_intact(e)        # a kernel library cut short
