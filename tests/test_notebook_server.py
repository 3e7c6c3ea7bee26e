"""JupyterLab opens every notebook, its .py and its .ipynb, after the pairing step of `make notebooks`.

JupyterLab with jupytext reads a notebook through jupytext's contents manager (the `jupyterlab_jupytext` server
extension that jupytext enables). For a paired .py/.ipynb it refuses the pair with HTTP 400 ("… .ipynb is more
recent than … .py") when the .ipynb's modification time is later than the .py's (by more than
`outdated_text_notebook_margin`, 1 s) and the two do not hold the same notebook (`jupytext --diff` finds a
difference). notebooks/build.py's pairing writes the .ipynb as jupytext reads the .py and with the .py's time.

Each test works on a copy of notebooks/NN_*.py and jupytext.toml in a temporary directory, the scripts an hour
old (a checkout older than the build, as a clone is), paired there by `build.pair`. The default tests call
jupytext's contents manager in-process (about 2 s in all); the slow one starts `jupyter server` on a free loopback
port with a token and reads every notebook through its contents API, as JupyterLab does (10–30 s, most of it
the server's start).
"""

import json
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

pytest.importorskip("jupytext", reason="the notebook tests need the test extra: pip install -e '.[test]'")
pytest.importorskip("jupyter_server", reason="the notebook tests need the test extra: pip install -e '.[test]'")

import jupytext  # noqa: E402
import nbformat  # noqa: E402
from tornado.web import HTTPError  # noqa: E402

from notebook_build import HERE, build  # noqa: E402

NAMES = [p.stem for p in build.sources()]
HOUR = 3600


def scripts_copy(tmp_path: Path) -> list[Path]:
    """notebooks/NN_*.py and jupytext.toml copied into tmp_path, their modification time an hour ago."""
    old = time.time() - HOUR
    for f in [*build.sources(), HERE / "jupytext.toml"]:
        shutil.copy(f, tmp_path / f.name)
        os.utime(tmp_path / f.name, (old, old))
    return sorted(tmp_path.glob("[0-9][0-9]_*.py"))


def paired_copy(tmp_path: Path) -> list[Path]:
    scripts = scripts_copy(tmp_path)
    build.pair(scripts)
    return scripts


def sources_of(nb) -> list[tuple[str, str]]:
    return [(c.cell_type, c.source) for c in nb.cells]


def contents_manager(root: Path):
    return jupytext.TextFileContentsManager(root_dir=str(root))


def test_pairing_writes_the_ipynb_as_jupytext_reads_the_script(tmp_path):
    """The two sides agree on both rules jupytext checks: the same notebook, and the .ipynb no newer."""
    for py in paired_copy(tmp_path):
        ipynb = py.with_suffix(".ipynb")
        assert ipynb.stat().st_mtime_ns == py.stat().st_mtime_ns, ipynb.name
        # jupytext's own comparison, the one behind the 400 (raises on any difference, metadata included)
        jupytext.compare.compare_notebooks(jupytext.read(ipynb), jupytext.read(py), fmt="py:percent",
                                           allow_expected_differences=False)


def test_the_contents_manager_opens_each_file_of_each_pair(tmp_path):
    """What JupyterLab asks for (type=notebook, content) answers a notebook: both files of every pair, also once
    the .ipynb is newer than its script (a copy or a `jupytext --sync` leaves it so)."""
    scripts = paired_copy(tmp_path)
    cm = contents_manager(tmp_path)
    for touched in (False, True):
        if touched:
            for py in scripts:
                os.utime(py.with_suffix(".ipynb"))
        for py in scripts:
            for name in (py.stem + ".ipynb", py.name):
                model = cm.get(name, content=True, type="notebook")
                assert model["type"] == "notebook", (name, touched)
                nbformat.validate(nbformat.from_dict(model["content"]))
                assert sources_of(nbformat.from_dict(model["content"])) == sources_of(jupytext.read(py))
                assert model["content"]["metadata"]["kernelspec"]["name"] == "python3"


def test_the_check_fails_on_the_pairing_that_gave_http_400(tmp_path):
    """The check above can fail: an .ipynb newer than its script with a kernelspec the script lacks (what the
    pairing wrote before the scripts named their kernelspec) is refused with HTTP 400, for both files."""
    py = scripts_copy(tmp_path)[0]
    nb = jupytext.read(py)
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    jupytext.write(nb, py.with_suffix(".ipynb"), fmt="ipynb")
    cm = contents_manager(tmp_path)
    for name in (py.stem + ".ipynb", py.name):
        with pytest.raises(HTTPError, match="is more recent than") as err:
            cm.get(name, content=True, type="notebook")
        assert err.value.status_code == 400


def test_saving_in_jupyter_leaves_the_script_unchanged(tmp_path):
    """A save of an unedited notebook (JupyterLab's PUT) rewrites both files; the script in git stays the same
    bytes: its header holds all that jupytext writes (the kernelspec; the jupytext version filtered out)."""
    scripts = paired_copy(tmp_path)
    cm = contents_manager(tmp_path)
    for py in scripts:
        before = py.read_bytes()
        for name in (py.stem + ".ipynb", py.name):
            model = cm.get(name, content=True, type="notebook")
            cm.save({"type": "notebook", "format": "json", "content": model["content"]}, name)
            assert py.read_bytes() == before, name
        assert sources_of(jupytext.read(py.with_suffix(".ipynb"))) == sources_of(jupytext.read(py))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    """`jupyter server` in root, on a free loopback port with a token; the user's Jupyter config left out
    (JUPYTER_CONFIG_DIR points into root), the environment's own (jupytext's server extension) read."""

    def __init__(self, root: Path, timeout: float = 180):
        self.token = os.urandom(12).hex()
        self.url = f"http://127.0.0.1:{free_port()}"
        env = dict(os.environ, JUPYTER_CONFIG_DIR=str(root / ".jupyter-config"),
                   JUPYTER_RUNTIME_DIR=str(root / ".jupyter-runtime"))
        self.log = open(root / ".server.log", "w+")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "jupyter_server", "--ServerApp.ip=127.0.0.1",
             f"--ServerApp.port={self.url.rsplit(':', 1)[1]}", "--ServerApp.port_retries=0",
             f"--IdentityProvider.token={self.token}", "--ServerApp.open_browser=False",
             "--ServerApp.allow_root=True", f"--ServerApp.root_dir={root}"],
            cwd=root, env=env, stdout=self.log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + timeout
        while True:
            try:
                if self.request("GET", "/api/status")[0] == 200:
                    return
            except OSError:
                pass
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self.stop()
                pytest.fail(f"jupyter server did not start:\n{self.output()[-3000:]}")
            time.sleep(0.25)

    def request(self, method: str, path: str, body: dict | None = None) -> tuple[int, dict]:
        req = urllib.request.Request(self.url + path, method=method,
                                     data=None if body is None else json.dumps(body).encode(),
                                     headers={"Authorization": f"token {self.token}",
                                              "Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=60) as r:
                return r.status, json.loads(r.read() or b"{}")
        except urllib.error.HTTPError as e:
            return e.code, json.loads(e.read() or b"{}")

    def output(self) -> str:
        self.log.flush()
        self.log.seek(0)
        return self.log.read()

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()


@pytest.mark.slow
def test_jupyter_server_serves_every_notebook(tmp_path):
    """GET /api/contents/NN_*.ipynb and NN_*.py (type=notebook, as JupyterLab opens a notebook) answer 200 and
    the notebook, for every notebook; a PUT (a save) answers 200 and leaves the script unchanged."""
    scripts = paired_copy(tmp_path)
    server = Server(tmp_path)
    try:
        for py in scripts:
            for name in (py.stem + ".ipynb", py.name):
                status, model = server.request("GET", f"/api/contents/{name}?type=notebook&content=1")
                assert status == 200, (name, model.get("message", "")[:2000])
                assert model["type"] == "notebook", name   # a .py read as a notebook: jupytext's manager
                nb = nbformat.from_dict(model["content"])
                nbformat.validate(nb)
                assert sources_of(nb) == sources_of(jupytext.read(py)), name
        py = scripts[0]
        before = py.read_bytes()
        status, model = server.request("GET", f"/api/contents/{py.name}?type=notebook&content=1")
        status, _ = server.request("PUT", f"/api/contents/{py.name}",
                                   {"type": "notebook", "format": "json", "content": model["content"]})
        assert status == 200
        assert py.read_bytes() == before
    finally:
        server.stop()
