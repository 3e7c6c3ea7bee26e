"""Atomic file output: every file fredholm writes goes to a temporary name in the target's directory and is
renamed into place, so that a failure or Ctrl-C never leaves a partial file behind."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Callable


def write_with(path: str | os.PathLike, writer: Callable[[str], None]) -> Path:
    """Call ``writer(tmp_path)`` to fill a temporary file beside ``path``, then rename it to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        writer(tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def write_atomic(path: str | os.PathLike, data: bytes | str) -> Path:
    """Write text (UTF-8) or bytes to ``path`` atomically."""
    raw = data.encode() if isinstance(data, str) else data

    def fill(tmp: str) -> None:
        with open(tmp, "wb") as fh:
            fh.write(raw)
    return write_with(path, fill)
