"""Renders on a Dask LocalCluster of two workers (fredholm/cluster.py) against the single-process render: the same
bits for a grey, a spectral and a time case, whatever the grouping of launches into tasks; a worker killed during
a render changes nothing; a failing task names its row; the CLI's exit codes and Ctrl-C as for local runs; a gate
subset and a compare row give the same verdicts and figures; a cmd: renderer's runs (its replicas) are tasks on
the workers, with the figures of a local run."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import analytic_cases
from fredholm import cli, gate
from fredholm import cluster as fc
from reference_renderer.render import render

FIELDS = ("n", "mean", "m2", "nan", "inf")


@pytest.fixture(scope="module")
def session():
    pytest.importorskip("distributed", reason="dask.distributed is not installed: pip install 'fredholm[cluster]'")
    s = fc.Session("local:2")
    yield s
    s.close()


def same(r1, r2) -> None:
    for f in FIELDS:
        a, b = getattr(r1.moments, f), getattr(r2.moments, f)
        assert a.dtype == b.dtype and np.array_equal(a, b), f   # NaN-free: equal means bitwise here
        assert getattr(r1.moments, f).tobytes() == getattr(r2.moments, f).tobytes(), f
    assert r1.tail.tobytes() == r2.tail.tobytes()
    assert (r1.vertices, r1.samples, r1.interrupted) == (r2.vertices, r2.samples, r2.interrupted)


# a small samples_per_launch: many launches (and tasks) from a quick render, so the fold order is exercised
CASES = [("interior_sphere", dict(rho=0.5, width=16, height=16), 2048, "f32"),
         ("spectral_sphere", dict(width=8, height=8), 256, "f64"),
         ("time_emission", dict(width=8), 512, "f32")]


@pytest.mark.parametrize("case,params,spp,precision", CASES, ids=[c[0] for c in CASES])
def test_cluster_render_is_bitwise_the_local_one(session, monkeypatch, case, params, spp, precision):
    scene = analytic_cases.get(case).scene(**params)
    npix = scene.width * scene.height
    kw = dict(samples=(64, 64 + spp), seed=11, precision=precision, samples_per_launch=npix * 32)
    local = render(scene, **kw)
    assert local.moments.mean.std() > 0    # a noisy image: a wrong fold order would show
    monkeypatch.setattr(fc, "TASKS_PER_THREAD", 1)
    for k in (1, 3):   # one launch per task, then three: the grouping does not change the bits
        monkeypatch.setattr(fc, "TASK_LAUNCHES", k)
        remote = session.render(scene, **kw)
        tasks = remote.stats["cluster"]["tasks"]
        assert tasks == spp // 32 if k == 1 else 1 < tasks < spp // 32
        same(local, remote)
    # and a different fold order does change them (so the equality above is not vacuous)
    a, b = render(scene, **{**kw, "samples_per_launch": npix * 64}), local
    assert not np.array_equal(a.moments.m2, b.moments.m2)


def test_worker_killed_mid_render_changes_nothing(session):
    scene = analytic_cases.get("interior_sphere").scene(rho=0.8, width=32, height=32)
    kw = dict(spp=4096, seed=5, samples_per_launch=1024 * 64)   # 8 tasks of 8 launches
    local = render(scene, **kw)
    killed = []

    def kill_one(done, total):
        if killed:
            return
        busy = {w: ks for w, ks in session.client.processing().items() if ks}
        if busy:
            w = next(iter(busy))
            pid = session.client.run(os.getpid, workers=[w])[w]
            os.kill(pid, signal.SIGKILL)
            killed.append(w)

    before = set(session.client.scheduler_info()["workers"])
    remote = session.render(scene, progress=kill_one, **kw)
    assert killed, "no worker was busy when the first launches came back"
    same(local, remote)
    session.client.wait_for_workers(2, timeout=60)   # the nanny restarts it (a new address)
    assert killed[0] in before and killed[0] not in session.client.scheduler_info()["workers"]


def test_failing_task_names_its_row(session):
    scene = analytic_cases.get("interior_sphere").scene(width=8, height=8)
    with pytest.raises(fc.TaskError, match=r"sphere_row_7: the task for samples 0:\d+ failed on the cluster: "
                                           r"KeyError: .*no_such_mutant"):
        session.render(scene, 64, mutant="no_such_mutant", label="sphere_row_7")


def test_cli_render_on_cluster_writes_the_local_file(session, tmp_path, monkeypatch, capsys):
    args = ["render", "interior_sphere", "--set", "width=16", "--set", "height=16", "--spp", "256", "--seed", "3"]
    assert cli.main(args + ["--out", str(tmp_path / "a.exr")]) == 0
    assert cli.main(args + ["--out", str(tmp_path / "b.exr"), "--cluster", session.client.scheduler.address]) == 0
    monkeypatch.setenv("FREDHOLM_CLUSTER", session.client.scheduler.address)
    assert cli.main(args + ["--out", str(tmp_path / "c.exr")]) == 0
    a = (tmp_path / "a.exr").read_bytes()
    assert a == (tmp_path / "b.exr").read_bytes() == (tmp_path / "c.exr").read_bytes()
    # exit codes as for a local run (--cluster "" is local): an unknown device, found on the worker; bad input
    # found on the host; a bad --cluster; no file left behind
    capsys.readouterr()
    d = ["--out", str(tmp_path / "d.exr")]
    local_rc = cli.main(args + d + ["--device", "no-such-device", "--cluster", ""])
    assert local_rc in (2, 3) and cli.main(args + d + ["--device", "no-such-device"]) == local_rc
    assert cli.main(args + d + ["--set", "rho=1.5"]) == 2
    assert cli.main(args + d + ["--cluster", "local:none"]) == 2
    assert not (tmp_path / "d.exr").exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == "fredholm: error: --cluster: 'local:none': 'none' is not a number of workers; write local:2"


def test_cluster_without_dask_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)   # import distributed raises ImportError
    rc = cli.main(["render", "interior_sphere", "--spp", "16", "--out", str(tmp_path / "x.exr"),
                   "--cluster", "local:2"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and not (tmp_path / "x.exr").exists()
    assert err[0] == ("fredholm: error: --cluster: dask.distributed is not installed; install it with "
                      "`pip install 'fredholm[cluster]'` (on every worker too)")


def test_ctrl_c_cancels_the_tasks_and_writes_nothing(session, tmp_path):
    out = tmp_path / "long.exr"
    env = {**os.environ, "FREDHOLM_CLUSTER": session.client.scheduler.address}
    p = subprocess.Popen([sys.executable, "-m", "fredholm", "render", "interior_sphere", "--spp", "1000000",
                          "--out", str(out)], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while not any(session.client.processing().values()):   # the render's tasks are running on the workers
        assert p.poll() is None and time.monotonic() - t0 < 60, p.stderr.read() if p.poll() is not None else ""
        time.sleep(0.1)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert "no file written" in err and not out.exists()
    t0 = time.monotonic()
    while any(session.client.processing().values()):   # the cancelled tasks leave the workers
        assert time.monotonic() - t0 < 30, session.client.processing()
        time.sleep(0.2)


def _figures(rep: dict) -> str:
    """A gate report without its timings (the only fields a cluster may change)."""
    rows = [{k: v for k, v in r.items() if k not in ("seconds", "samples_per_second")} for r in rep["cases"]]
    return json.dumps([rows, rep["variance_calibration"], rep["passed"], rep["level_per_test"]], sort_keys=True)


def test_gate_subset_on_the_cluster_is_the_local_one(session, tmp_path, capsys):
    args = ["check", "time_emission", "--seed", "4"]
    assert cli.main(args + ["--out", str(tmp_path / "local")]) == 0
    assert cli.main(args + ["--out", str(tmp_path / "remote"), "--cluster", session.client.scheduler.address]) == 0
    loc, rem = (json.loads((tmp_path / d / "check.json").read_text()) for d in ("local", "remote"))
    assert len(loc["cases"]) == 2 and _figures(loc) == _figures(rem)
    assert "cluster" not in loc and rem["cluster"]["workers"] == 2
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if x.startswith("cluster: "))
    assert line.startswith("cluster: 2 workers (2 threads) on 1 host") and len(line) < 120   # a CI log's width
    # a planted bug fails the same checks with the same figures (exit 1 as for a local run)
    kw = dict(seed=4, cases=["time_emission"], with_convergence=False, mutant="emission_phase_wrong",
              stop_on_fail=True)
    bad_local, bad_remote = gate.run(**kw), gate.run(**kw, cluster=session)
    assert not bad_local["passed"] and _figures(bad_local) == _figures(bad_remote)


def test_compare_on_the_cluster_states_it_and_judges_alike(session, tmp_path, capsys):
    args = ["compare", "--renderer", "reference", "interior_cap", "--counts", "64,256", "--quiet"]
    assert cli.main(args + ["--out", str(tmp_path / "local")]) == 0
    assert cli.main(args + ["--out", str(tmp_path / "remote"), "--cluster", session.client.scheduler.address]) == 0
    loc, rem = (json.loads((tmp_path / d / "report.json").read_text()) for d in ("local", "remote"))
    fig = lambda rep: [{k: v for k, v in r["gate"].items() if k not in ("seconds", "samples_per_second")}  # noqa
                       for r in rep["runs"]]
    assert fig(loc) == fig(rem) and "cluster" not in loc
    assert rem["cluster"]["workers"] == 2 and rem["cluster"]["wall_seconds"] > 0
    md = (tmp_path / "remote" / "report.md").read_text()
    assert "The reference tracer rendered on a Dask cluster: 2 workers" in md


def test_cmd_renderer_runs_on_the_workers(session, tmp_path, capsys):
    from pathlib import Path

    standin = Path(__file__).parent / "standin_renderer" / "renderers.toml"
    args = ["compare", "--renderers", str(standin), "--renderer", "cmd:standin_replicas", "convex_furnace",
            "--set", "convex_furnace.width=8", "--counts", "16", "--quiet"]
    assert cli.main(args + ["--out", str(tmp_path / "local")]) == 0
    assert cli.main(args + ["--out", str(tmp_path / "remote"), "--cluster", session.client.scheduler.address]) == 0
    loc, rem = (json.loads((tmp_path / d / "report.json").read_text()) for d in ("local", "remote"))
    assert [r["gate"]["z"] for r in loc["runs"]] == [r["gate"]["z"] for r in rem["runs"]]   # the same seeds
    assert rem["runs"][0]["info"]["replicas"]["R"] == 4
    assert loc["runs"][0]["info"]["ran_on"].endswith(f":{os.getpid()}")
    assert not rem["runs"][0]["info"]["ran_on"].endswith(f":{os.getpid()}")   # a worker ran the command
    md = (tmp_path / "remote" / "report.md").read_text()
    assert "cmd:standin_replicas rendered on a Dask cluster: 2 workers" in md
