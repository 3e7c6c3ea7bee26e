"""The command line as users meet it: closed forms, determinism, merging, and bad input."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from fredholm import cli, options

FREDHOLM = [sys.executable, "-m", "fredholm"]


def run(*args, cwd=None):
    return subprocess.run(FREDHOLM + list(args), capture_output=True, text=True, cwd=cwd,
                          env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})


@pytest.mark.parametrize("max_depth", [-1, 3])
def test_render_matches_closed_form(tmp_path, max_depth):
    p = run("render", "interior_sphere", "--set", "rho=0.5", "--set", f"max_depth={max_depth}", "--spp", "256",
            "--json", "--out", str(tmp_path / "a.exr"))
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    e = 2.0 if max_depth < 0 else 1.875
    for m, se in zip(d["mean"], d["stderr"]):
        assert abs(m - e) <= 4 * max(se, 1e-6 * e)
    for key in ("scene", "spp", "seed", "precision", "width", "height", "device", "build_options", "build_seconds",
                "render_seconds", "samples_per_second", "mean", "nan_count", "inf_count"):
        assert key in d
    assert d["device"]["platform"] and d["device"]["driver_version"]
    assert d["nan_count"] == 0 and d["inf_count"] == 0


def test_same_seed_same_file_and_merge(tmp_path):
    t = tmp_path
    base = ["render", "interior_sphere", "--set", "rho=0.7", "--set", "nee=true", "--seed", "3"]
    assert run(*base, "--spp", "64", "--out", str(t / "a.exr")).returncode == 0
    assert run(*base, "--spp", "64", "--out", str(t / "b.exr")).returncode == 0
    assert (t / "a.exr").read_bytes() == (t / "b.exr").read_bytes()
    assert run(*base, "--samples", "0:32", "--out", str(t / "p1.exr")).returncode == 0
    assert run(*base, "--samples", "32:64", "--out", str(t / "p2.exr")).returncode == 0
    p = run("merge", str(t / "p1.exr"), str(t / "p2.exr"), "--out", str(t / "m.exr"))
    assert p.returncode == 0, p.stderr
    from reference_renderer import exr

    one, _ = exr.read(t / "a.exr")
    merged, meta = exr.read(t / "m.exr")
    assert np.array_equal(one.n, merged.n)
    assert np.allclose(one.mean, merged.mean, rtol=1e-12, atol=0)
    assert np.allclose(one.m2, merged.m2, rtol=1e-9, atol=1e-12)
    assert [b["samples"] for b in meta["batches"]] == [[0, 32], [32, 64]]
    # the same batch twice is refused
    p = run("merge", str(t / "p1.exr"), str(t / "p1.exr"), "--out", str(t / "bad.exr"))
    assert p.returncode == 2 and "overlap" in p.stderr and not (t / "bad.exr").exists()


def _scene(tmp_path, d, name="s.json"):
    path = tmp_path / name
    path.write_text(d if isinstance(d, str) else json.dumps(d))
    return str(path)


GOOD = {"sensor": {"type": "perspective", "width": 8, "height": 8},
        "materials": {"w": {"type": "lambert", "albedo": 0.5}},
        "shapes": [{"type": "sphere", "radius": 1, "orientation": "inward", "material": "w",
                    "emission": {"radiance": 1.0}}]}


def _with(path, value):
    d = json.loads(json.dumps(GOOD))
    cur = d
    for k in path[:-1]:
        cur = cur[k]
    cur[path[-1]] = value
    return d


BAD = [
    ("malformed", "{\"shapes\": [", "malformed JSON"),
    ("unknown_key", {**GOOD, "lighting": 1}, "lighting: unknown key"),
    ("nan_radiance", json.dumps(_with(["shapes", 0, "emission", "radiance"], 1.0)).replace("1.0}", "NaN}"),
     "shapes[0].emission.radiance"),
    ("negative_radiance", _with(["shapes", 0, "emission", "radiance"], -1.0), "shapes[0].emission.radiance"),
    ("albedo_above_one", _with(["materials", "w", "albedo"], 1.2), "materials.w.albedo"),
    ("missing_mesh", _with(["shapes", 0], {"type": "mesh", "file": "nope.obj"}), "shapes[0].file"),
    ("zero_radius", _with(["shapes", 0, "radius"], 0), "shapes[0].radius"),
]


@pytest.mark.parametrize("name,content,field", BAD, ids=[b[0] for b in BAD])
def test_bad_scene_one_line_exit_2(tmp_path, name, content, field):
    out = tmp_path / "x.exr"
    p = run("render", _scene(tmp_path, content), "--spp", "4", "--out", str(out))
    assert p.returncode == 2, (p.stdout, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in p.stderr, p.stderr
    assert field in lines[0], lines[0]
    assert not out.exists() and os.listdir(tmp_path) == ["s.json"]


@pytest.mark.parametrize("args,field", [
    (["--spp", "0"], "--spp"),
    (["--spp", "-3"], "--spp"),
    (["--spp", "4", "--set", "rho=1.5"], "rho"),
    (["--spp", "4", "--set", "colour=1"], "colour"),
    (["--spp", "4", "--width", "200000", "--height", "200000"], "--width/--height"),
    (["--samples", "9:3"], "--samples"),
    (["--spp", "4", "--set", "max_depth=-1", "--set", "rr=off"], "max_depth"),
])
def test_bad_options_one_line_exit_2(tmp_path, args, field):
    out = tmp_path / "x.exr"
    p = run("render", "interior_sphere", *args, "--out", str(out))
    assert p.returncode == 2, (p.stdout, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in p.stderr and field in lines[0], p.stderr
    assert not out.exists()


def test_non_physical_albedo_allowed(tmp_path):
    d = _with(["materials", "w", "albedo"], 1.2)
    d["non_physical"] = True
    d["integrator"] = {"max_depth": 2, "rr": "off"}
    p = run("render", _scene(tmp_path, d), "--spp", "2", "--json", "--out", str(tmp_path / "x.exr"))
    assert p.returncode == 0, p.stderr
    assert abs(json.loads(p.stdout)["mean"][0] - (1 + 1.2 + 1.44)) < 1e-4


def test_unknown_case_and_missing_file(tmp_path):
    p = run("render", "no_such_case", "--spp", "4", "--out", str(tmp_path / "x.exr"))
    assert p.returncode == 2 and "interior_sphere" in p.stderr
    p = run("render", "missing.json", "--spp", "4", "--out", str(tmp_path / "x.exr"))
    assert p.returncode == 2 and "not found" in p.stderr


def test_no_platform_exit_3(tmp_path, monkeypatch, capsys):
    from reference_renderer import device

    monkeypatch.setattr(device, "_platforms", lambda: [])
    monkeypatch.setattr(device, "_CACHE", {})
    rc = cli.main(["render", "interior_sphere", "--spp", "4", "--out", str(tmp_path / "x.exr")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 3 and len(err) == 1 and "OpenCL" in err[0] and "pip install" in err[0]
    assert not (tmp_path / "x.exr").exists()


def test_interrupt_leaves_no_file(tmp_path, monkeypatch, capsys):
    from fredholm import progress

    def boom(desc):
        def cb(done, total):
            raise KeyboardInterrupt
        return cb, lambda: None

    monkeypatch.setattr(progress, "samples", boom)
    rc = cli.main(["render", "interior_sphere", "--spp", "4", "--out", str(tmp_path / "x.exr")])
    assert rc == 130 and not (tmp_path / "x.exr").exists()


def test_scene_file_with_mesh_and_set(tmp_path):
    import trimesh

    trimesh.creation.icosphere(subdivisions=2).export(tmp_path / "ico.obj")
    d = {"sensor": {"width": 8, "height": 8}, "materials": {"w": {"type": "lambert", "albedo": 0.5}},
         "shapes": [{"type": "mesh", "file": "ico.obj", "flip_normals": True, "material": "w",
                     "emission": {"radiance": 1}}], "integrator": {"nee": True}}
    p = run("render", _scene(tmp_path, d), "--set", "materials.w.albedo=0.8", "--spp", "64", "--json",
            "--out", str(tmp_path / "m.exr"))
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert abs(out["mean"][0] - 5.0) < 5 * out["stderr"][0]
    assert "-DHAS_MESHES" in out["build_options"]


@pytest.mark.parametrize("case, sets", [("closed_box", []), ("interior_sphere", ["rho=[0.3, 0.6, 0.9]"])])
def test_render_json_z_is_the_gates(tmp_path, case, sets):
    """render --json's z, p and stderr are the gate's judge of the same image: for the closed box (PER_PIXEL =
    False) σ is the between-probe spread, not the Monte Carlo standard error alone (which the summary keeps as
    mc_stderr, and which is smaller there); for a colour interior sphere each channel is judged on its own."""
    from fredholm import gate
    from reference_renderer import exr

    out = tmp_path / "a.exr"
    args = [x for s in sets for x in ("--set", s)]
    p = run("render", case, *args, "--spp", "32", "--seed", "5", "--json", "--out", str(out))
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    moments, _ = exr.read(out)
    params = dict(options.parse_sets(sets))
    r = gate.judge(gate.Check(case, case, dict(params), "f32", 32), moments, 1e-3, 0.0)
    rows = r.channels or [{"z": r.z, "p": r.p_value, "sigma": r.stderr}] * 3
    for c in range(3):
        assert d["z"][c] == pytest.approx(rows[c]["z"], rel=1e-12)
        assert d["p"][c] == pytest.approx(rows[c]["p"], rel=1e-9)
        assert d["stderr"][c] == pytest.approx(rows[c]["sigma"], rel=1e-12)
    if case == "closed_box":
        assert d["sigma_from"] == "between-probe spread"
        assert all(s > 1.2 * m for s, m in zip(d["stderr"], d["mc_stderr"]))
