"""Progress on stderr (fredholm/progress.py): a tqdm bar when stderr is a terminal, nothing when it is not or with
`--quiet`. Through the command line in a pseudo-terminal (python's pty module): `fredholm render` of an 8x8
case at 4 spp, a second or two each; the bars of compare and check on a stream that says it is a terminal."""

import fcntl
import io
import os
import pty
import re
import struct
import subprocess
import sys
import termios
from types import SimpleNamespace

from fredholm import cli, progress

BAR = re.compile(r"\d+%\|")   # tqdm's "NN%|████|" (a bar with a known total)


def _in_pty(args: list[str], cwd) -> tuple[int, str]:
    """Run fredholm with stdin, stdout and stderr on a pseudo-terminal; its exit code and everything it wrote."""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 40, 120, 0, 0))   # a terminal 120 columns wide
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    p = subprocess.Popen([sys.executable, "-m", "fredholm", *args], stdin=slave, stdout=slave, stderr=slave,
                         cwd=cwd, env=env)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 65536)
        except OSError:   # EIO: the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    return p.wait(timeout=600), b"".join(chunks).decode(errors="replace")


RENDER = ["render", "convex_furnace", "--spp", "4", "--width", "8", "--out", "a.exr"]


def test_a_terminal_shows_the_bar_and_quiet_hides_it(tmp_path):
    rc, text = _in_pty(RENDER, tmp_path)
    assert rc == 0, text
    assert BAR.search(text) and "convex_furnace" in text and "spp" in text, text
    rc, text = _in_pty(["--quiet", *RENDER], tmp_path)
    assert rc == 0, text
    assert not BAR.search(text) and "\r" not in text.replace("\r\n", "\n"), repr(text)
    assert "a.exr: 8x8, 4 spp" in text


def test_no_terminal_no_progress(tmp_path):
    p = subprocess.run([sys.executable, "-m", "fredholm", *RENDER], capture_output=True, text=True, cwd=tmp_path,
                       env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    assert p.returncode == 0 and p.stderr == "", p.stderr
    assert p.stdout.startswith("a.exr: 8x8, 4 spp")


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def _terminal(monkeypatch) -> _Terminal:
    """stderr replaced by a stream that says it is a terminal (in the test's body: pytest sets its own capture
    stream at the start of each phase)."""
    err = _Terminal()
    monkeypatch.setattr(sys, "stderr", err)
    monkeypatch.setattr(progress, "_QUIET", False)
    return err


def test_compare_bar_and_render_lines(monkeypatch):
    terminal = _terminal(monkeypatch)
    rows = [SimpleNamespace(label="row_a"), SimpleNamespace(label="row_b")]
    renderers = [SimpleNamespace(name="reference"), SimpleNamespace(name="other")]
    cb, close = progress.runs(rows, renderers, "fredholm compare")
    run = SimpleNamespace(row=rows[1], renderer="other",
                          points=[{"spp": 64, "render_seconds": 0.5, "metrics": {"rmse": 0.0123}}])
    cb(run, 0)
    close()
    text = terminal.getvalue()
    assert re.search(r"row_b\s+other\s+64 spp  RMSE 0\.0123  0\.5 s", text), text
    assert "3/4" in text and "fredholm compare row_b other" in text, text   # three runs done before it


def test_check_bar_and_quiet(monkeypatch):
    terminal = _terminal(monkeypatch)
    cb, close = progress.checks(2, "fredholm check")
    cb(SimpleNamespace(check=SimpleNamespace(label="furnace")))
    close()
    assert "1/2" in terminal.getvalue() and "furnace" in terminal.getvalue()
    for argv in (["--quiet", "merge", "a.exr", "--out", "b.exr"], ["bench", "--quiet", "--runs", "0"],
                 ["check", "--quiet", "--alpha", "2"]):
        monkeypatch.setattr(progress, "_QUIET", False)
        assert cli.main(argv) == 2   # bad input, at once; --quiet global or the subcommand's
        assert not progress.enabled(), argv
    assert progress.checks(2)[0] is None and progress.samples("x")[0] is None
    before = terminal.getvalue()
    with progress.bar(3, "x") as b:
        b.update(3)
    assert terminal.getvalue() == before


def test_brdf_suite_bar(monkeypatch):
    """`fredholm brdfs` (and the BRDF phase of `fredholm check`) shows a bar over the models' configurations on a
    terminal, and none with --quiet."""
    from fredholm import brdf_suite

    terminal = _terminal(monkeypatch)
    monkeypatch.setattr(brdf_suite.suite, "model_results", lambda *a, **k: [])
    monkeypatch.setattr(brdf_suite.suite, "extreme_results", lambda *a, **k: [])
    monkeypatch.setattr(brdf_suite, "decide", lambda res, alpha=None: res)
    brdf_suite.results(["lambert"])
    assert "fredholm brdfs lambert" in terminal.getvalue(), terminal.getvalue()
    monkeypatch.setattr(progress, "_QUIET", False)
    assert cli.main(["brdfs", "--quiet", "no_such_model"]) == 2
    assert not progress.enabled()
    before = terminal.getvalue()
    brdf_suite.results(["lambert"])
    assert terminal.getvalue() == before
