"""The `cmd:` adapter (fredholm/adapters/cmd.py) with the stand-in command-line renderer
(tests/standin_renderer/standin.py, described in tests/standin_renderer/renderers.toml).

The row judged for the catch rates is the convex furnace at its compare base (32 × 32): a convex Lambertian
sphere in a constant environment. Light leaving the sphere has scattered once, so a path of BSDF samples (the
stand-in's) gives every pixel inside or outside the silhouette its exact value, and only the pixels the
silhouette crosses have a variance: `--detect 0.05%` is reached at about 400 spp (4 runs of the command: the
pilot of 16 and 25, 100, 400), where the interior sphere (Bernoulli roulette variance) would need ~10⁵ times
more samples. A planted +0.1 % (STANDIN_SCALE = 1.001) is then named biased by the whole-image test in every seed,
and the stand-in as it is in none. The failure tests run an 8 × 8 image."""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import pytest

from fredholm import adapters, cli, compare, coverage
from fredholm.adapters import cmd_renderers as cr
from fredholm.adapters.cmd import CmdAdapter
from reference_renderer.errors import InputError

STANDIN = Path(__file__).parent / "standin_renderer"
FILE = STANDIN / "renderers.toml"
COMMAND = "{python} {here}/standin.py {scene} --out {out} --spp {spp} --seed {seed}"
VARIANCE = ["var.R", "var.G", "var.B"]
TARGET = 0.0005   # --detect 0.05%


def standin(name: str = "t", extra: str = "", **table) -> CmdAdapter:
    """The stand-in with extra arguments and description fields (its variance channels unless told)."""
    t = {"command": f"{COMMAND} {extra}".strip(), "timeout": 120, "image": {"variance": VARIANCE}, **table}
    return CmdAdapter(cr.parse_one(name, t, "test", str(STANDIN)))


@pytest.fixture
def scratch(tmp_path, monkeypatch):
    """The temporary directory every scratch directory goes into, checked empty after the test."""
    d = tmp_path / "tmp"
    d.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(d))
    yield d
    assert not list(d.iterdir()), "left behind: " + ", ".join(p.name for p in d.iterdir())


def small_row(counts=(16,), **params):
    return compare.plan(counts=counts, sets=[f"convex_furnace.{k}={v}" for k, v in {"width": 8, **params}.items()])[0]


# ---------------------------------------------------------------------------------------------------------------
# the description


def test_renderer_file_describes_the_standin():
    found = cr.load(FILE)
    assert set(found) == {"standin", "standin_biased", "standin_replicas"}
    d = found["standin"]
    assert d.format == "fredholm" and d.takes_seed and d.takes_spp and d.has_variance
    assert d.here == str(STANDIN.resolve()) and dict(found["standin_biased"].env) == {"STANDIN_SCALE": "1.001"}
    assert CmdAdapter(found["standin_replicas"]).replicas == 4 and CmdAdapter(d).replicas is None
    assert CmdAdapter(d).available() == (True, "")
    assert adapters.get(f"cmd:{FILE}#standin").name == "cmd:standin"


@pytest.mark.parametrize("table, field, fix", [
    ({}, "t.command", "write command ="),
    ({"command": "r {scene} {sp}"}, "t.command", "use {scene}"),
    ({"command": "r {scene} {seed}"}, "t.command", "add {spp}"),
    ({"command": "r {scene} {spp}"}, "t.command", "add {seed}"),
    ({"command": "r {spp} {seed}", "format": "obj"}, "t.format", "use fredholm, pbrt, mitsuba"),
    ({"command": "r {spp} {seed}", "timeout": -1}, "t.timeout", "write timeout = 600"),
    ({"command": "r {spp} {seed}", "replicas": 1}, "t.replicas", "write replicas = 16"),
    ({"command": "r {spp} {seed}", "env": {"A": True}}, "t.env", "write env ="),
    ({"command": "r {spp} {seed}", "variant": "scalar_rgb"}, "t.variant", 'format = "mitsuba"'),
    ({"command": "r {spp} {seed}", "image": {"file": "../x.exr"}}, "t.image.file", "write file ="),
    ({"command": "r {spp} {seed}", "image": {"mean": ["R", "G"]}}, "t.image.mean", "write image.mean"),
    ({"command": "r {spp} {seed}", "image": {"variance": ["V"]}}, "t.image.variance", "one per mean channel"),
    ({"command": "r {spp} {seed}", "colour": 1}, "t.colour", "use command"),
])
def test_each_bad_field_is_one_line_naming_it(table, field, fix):
    with pytest.raises(InputError) as e:
        cr.parse_one("t", table, "test", ".")
    assert e.value.field == f"test: {field}" and fix in e.value.fix


def test_format_carrying_the_count_needs_no_placeholder():
    d = cr.parse_one("p", {"command": "pbrt {scene} --outfile {out}", "format": "pbrt"}, "test", ".")
    assert d.takes_spp and d.takes_seed and not d.has_variance
    ok, why = CmdAdapter(d).available()
    assert ok or why.startswith("cmd:p: the program 'pbrt' is not found or not executable")


def test_cli_bad_descriptions_exit_2_with_one_line(tmp_path, capsys):
    bad = tmp_path / "r.toml"
    bad.write_text('[x]\ncommand = "r {scene} {spp} {seed}"\ntimeout = "soon"\n')
    args = ["compare", "convex_furnace", "--out", str(tmp_path / "o"), "--quiet"]
    assert cli.main(args + ["--renderers", str(bad), "--renderer", "cmd:x"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"fredholm: error: --renderers {bad}: x.timeout: 'soon' is not a positive number of seconds; "
                   "write timeout = 600"]
    assert cli.main(args + ["--renderer", "cmd:nosuch"]) == 2
    assert "cmd:nosuch: no renderer 'nosuch' is described" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


# ---------------------------------------------------------------------------------------------------------------
# the catch: --detect 0.05% on the convex furnace


def catch(seeds) -> tuple[list, list]:
    cr.describe(cr.load(FILE))
    rows = compare.plan(["convex_furnace"])
    ads = [adapters.get("cmd:standin"), adapters.get("cmd:standin_biased")]
    good, bad = [], []
    for s in seeds:
        rep = compare.run(ads, rows, seed=s, detect=TARGET, image_metrics=False)
        g, b = rep["runs"]
        good.append(g)
        bad.append(b)
    return good, bad


def _assert_catch(good, bad):
    for r in good + bad:
        assert r.status == "ok", r.verdict_text
    assert [r.verdict for r in bad] == ["biased"] * len(bad), [r.verdict_text for r in bad]
    # by the whole-image test, at the 0.1 % planted
    assert all(r.gate["p_value"] < r.gate["level"] for r in bad)
    assert [r.verdict for r in good] == ["no bias detected"] * len(good), [r.verdict_text for r in good]
    # the budget reached the target (the pilot's estimate has its own error: within 10 %)
    assert all(r.budget["reached"] <= 1.1 * TARGET and not r.budget["capped"] for r in good + bad)


def test_planted_bias_caught_at_detect_one_seed(scratch):
    _assert_catch(*catch([1]))


@pytest.mark.slow
def test_planted_bias_caught_in_20_of_20_seeds_and_correct_in_0_of_20(scratch):
    _assert_catch(*catch(range(1, 21)))


def test_replicas_give_the_variance_when_the_image_has_none(scratch):
    ad = standin("rep", "--no-variance", replicas=4, image={})
    run = compare.run_one(ad, small_row(), 1, 1e-3, image_metrics=False)
    assert run.status == "ok" and run.verdict == "no bias detected", run.verdict_text
    rep = run.info["replicas"]
    assert rep["R"] == 4 and rep["spp_per_replica"] == 4 and len(set(rep["seeds"])) == 4
    assert run.info["variance"] == "none (replicas)" and run.last.dof is not None


# ---------------------------------------------------------------------------------------------------------------
# failures: each is `failed` with the reason, and leaves nothing behind


@pytest.mark.parametrize("extra, words", [
    ("--fail crash", ["exit code 1", "RuntimeError: standin: planted crash"]),
    ("--fail abort", ["killed by signal SIGABRT", "standin: about to abort"]),
    ("--fail no-image", ["exit code 0 but no image image.exr", "standin: rendered, writing nothing"]),
    ("--fail wrong-size", ["exit code 0 but the image is 4x8, the scene 8x8 (width x height)"]),
])
def test_failing_command_is_failed_with_its_reason(scratch, extra, words):
    run = compare.run_one(standin("bad", extra), small_row(), 1, 1e-3, image_metrics=False)
    assert run.status == "failed" and run.verdict == "failed"
    for w in words:
        assert w in run.reason, run.reason
    assert run.reason.startswith("CommandFailed: cmd:bad: ")


def test_missing_channel_and_unsupported_scene_are_failed(scratch):
    run = compare.run_one(standin("ch", image={"variance": ["V.R", "V.G", "V.B"]}), small_row(), 1, 1e-3,
                          image_metrics=False)
    assert run.status == "failed" and "image.exr has no channel V.R (it has B, G, R, var.B" in run.reason
    row = compare.plan(counts=(4,), sets=["mesh_furnace.width=8"])[0]
    run = compare.run_one(standin(), row, 1, 1e-3, image_metrics=False)
    assert run.status == "failed" and "exit code 2" in run.reason and "unsupported scene: shapes[0]: 'mesh': spheres only" in run.reason


def _dead(pids) -> bool:
    """No process of `pids` runs (gone, or a zombie not yet reaped by the init process it was left to)."""
    for _ in range(50):
        states = []
        for pid in pids:
            try:
                states.append(Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[0])
            except (FileNotFoundError, ProcessLookupError):
                states.append("gone")
        if all(s in ("gone", "Z", "X") for s in states):
            return True
        time.sleep(0.1)
    return False


def test_hang_past_max_seconds_kills_the_process_group(scratch, tmp_path, monkeypatch):
    pidfile = tmp_path / "pids"
    monkeypatch.setenv("STANDIN_PIDFILE", str(pidfile))
    t = time.perf_counter()
    run = compare.run_one(standin("hang", "--fail hang"), small_row(), 1, 1e-3, image_metrics=False,
                          max_seconds=1.5)
    assert time.perf_counter() - t < 60
    assert run.status == "failed" and "OutOfTime: cmd:hang: killed at the row's time cap (--max-seconds)" in run.reason
    pids = [int(x) for x in pidfile.read_text().split()]
    assert len(pids) == 2 and _dead(pids)   # the renderer and the child it started


def test_hang_past_the_timeout_is_failed():
    run = compare.run_one(standin("slow", "--fail hang", timeout=1), small_row(), 1, 1e-3, image_metrics=False)
    assert run.status == "failed" and "killed after its timeout of 1 s; stderr: standin: hanging" in run.reason


def test_cap_mid_series_judges_what_the_row_reached(scratch):
    run = compare.run_one(standin("later", "--hang-above 16"), small_row(counts=(16, 4096)), 1, 1e-3,
                          image_metrics=False, max_seconds=3)
    assert run.status == "ok" and run.verdict == "no bias detected", run.verdict_text
    assert [p["spp"] for p in run.points] == [16]
    assert "the 3 s cap stopped the render of 4096 spp" in run.verdict_text and "judged at 16 spp" in run.verdict_text


def test_ctrl_c_kills_the_command(scratch, tmp_path, monkeypatch):
    from fredholm.adapters import cmd

    pidfile = tmp_path / "pids"
    monkeypatch.setenv("STANDIN_PIDFILE", str(pidfile))
    ad = standin("int", "--fail hang")
    real = cmd.subprocess.Popen.wait

    def interrupted(self, timeout=None):
        if timeout is not None and timeout > 5:   # the renderer's wait, not the kill's
            for _ in range(200):
                if pidfile.exists() and len(pidfile.read_text().split()) == 2:
                    break
                time.sleep(0.05)
            raise KeyboardInterrupt
        return real(self, timeout)

    monkeypatch.setattr(cmd.subprocess.Popen, "wait", interrupted)
    with pytest.raises(KeyboardInterrupt):
        compare.run_one(ad, small_row(), 1, 1e-3, image_metrics=False)
    assert _dead([int(x) for x in pidfile.read_text().split()])


# ---------------------------------------------------------------------------------------------------------------
# coverage, plans, the CLI


def test_coverage_says_what_a_format_cannot_express():
    fred = standin()
    pbrt = CmdAdapter(cr.parse_one("p", {"command": "pbrt {scene}", "format": "pbrt"}, "test", "."))
    mits = CmdAdapter(cr.parse_one("m", {"command": "mitsuba {scene} -o {out}", "format": "mitsuba"}, "test", "."))
    assert coverage.cell(fred, "form_factors", {})["translated"]
    c = coverage.cell(pbrt, "form_factors", {})
    assert not c["translated"] and c["reason"].startswith("probe sensor: pbrt-v4 has cameras only")
    assert coverage.cell(pbrt, "convex_furnace", {})["translated"]
    c = coverage.cell(mits, "form_factors", {})
    assert not c["translated"] and "irradiance probes" in c["reason"]
    assert "luminance" in coverage.cell(pbrt, "convex_furnace", {})["model_definition"]


def test_plan_with_inline_renderers_runs_on_the_cli(scratch, tmp_path, capsys):
    plan = tmp_path / "plan.toml"
    plan.write_text(f'''
[renderers.inline]
command = "{{python}} {STANDIN}/standin.py {{scene}} --out {{out}} --spp {{spp}} --seed {{seed}}"
image = {{ variance = ["var.R", "var.G", "var.B"] }}

[[row]]
case = "convex_furnace"
parameters = {{ width = 8 }}
counts = [16]
''')
    out = tmp_path / "o"
    assert cli.main(["compare", "--plan", str(plan), "--renderer", "cmd:inline", "--out", str(out), "--quiet"]) == 0
    assert "cmd:inline" in capsys.readouterr().out and (out / "report.json").is_file()
    # a renderer that failed on a row outranks a finding: exit code 4
    rep = compare.run([standin("c", "--fail crash")], [small_row(counts=(4,))], image_metrics=False)
    assert compare.exit_code(rep) == 4 and rep["failed_renderers"] == ["cmd:c"]

