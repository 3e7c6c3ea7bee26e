"""`pbrt[:PATH]`, pbrt-v4 through the cmd: adapter (fredholm/adapters/pbrt_cmd.py): where the binary is found,
the command line and the scene file it runs, the samplesPerPixel read back, the replicas; checked with a
stand-in binary written here (a script that writes the image a pbrt-v4 rgb film would), so pbrt is not needed.
The real render at the end skips with one line where no pbrt-v4 binary is found."""

import json
import os
import re
import shlex
import sys

import numpy as np
import pytest

import analytic_cases
from fredholm import cli
from fredholm.adapters import Request, get
from fredholm.adapters import pbrt as pb
from fredholm.adapters import pbrt_cmd

FAKE = r'''#!{python}
import json, os, re, sys
import numpy as np
import OpenEXR
a = sys.argv[1:]
scene = a[-1]
text = open(scene).read()
w, h = (int(x) for x in re.search(r'xresolution" \[ (\d+) \] "integer yresolution" \[ (\d+) \]', text).groups())
name = re.search(r'"string filename" \[ "([^"]+)" \]', text).group(1)
spp, seed = int(a[a.index("--spp") + 1]), int(a[a.index("--seed") + 1])
rng = np.random.default_rng(seed)
img = (float(os.environ.get("FAKE_PBRT_VALUE", "1")) * (1 + 0.01 * rng.standard_normal((h, w)))).astype(np.float32)
with open(os.environ["FAKE_PBRT_LOG"], "a") as f:
    f.write(json.dumps({{"argv": sys.argv, "cwd": os.getcwd(), "scene": text}}) + "\n")
header = {{"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage,
          "samplesPerPixel": int(os.environ.get("FAKE_PBRT_SPP", spp)), "renderTimeSeconds": 0.25}}
OpenEXR.File(header, {{c: img.copy() for c in "RGB"}}).write(name)
'''


@pytest.fixture
def fake_pbrt(tmp_path, monkeypatch):
    exe = tmp_path / "bin" / "pbrt"
    exe.parent.mkdir()
    exe.write_text(FAKE.format(python=sys.executable))
    exe.chmod(0o755)
    log = tmp_path / "log.jsonl"
    monkeypatch.setenv("FAKE_PBRT_LOG", str(log))
    monkeypatch.delenv(pbrt_cmd.ENV, raising=False)
    return exe, log


def _runs(log):
    return [json.loads(x) for x in log.read_text().splitlines()]


def test_binary_from_the_spec_the_environment_or_path(fake_pbrt, monkeypatch, tmp_path):
    exe, _ = fake_pbrt
    assert get(f"pbrt:{exe}").available() == (True, "")
    monkeypatch.setenv(pbrt_cmd.ENV, str(exe))
    ad = get("pbrt")
    assert ad.binary == str(exe) and ad.found_by == pbrt_cmd.ENV and ad.available()[0]
    monkeypatch.delenv(pbrt_cmd.ENV)
    monkeypatch.setenv("PATH", f"{exe.parent}{os.pathsep}{os.environ['PATH']}")
    ad = get("pbrt")
    assert ad.binary == str(exe) and ad.found_by == "PATH"
    monkeypatch.setenv("PATH", str(tmp_path / "nowhere"))
    ok, why = get("pbrt").available()
    assert not ok and "pbrt:PATH" in why and pbrt_cmd.ENV in why and "docs/pbrt.md" in why
    assert get("pbrt").name == get(f"pbrt:{exe}").name == "pbrt"   # no machine path in the report's names


def test_a_relative_binary_runs_from_the_scratch_directory(fake_pbrt, monkeypatch):
    """pbrt:RELATIVE/PATH (docs/pbrt.md's `pbrt:pbrt-build/pbrt`) names the binary from where fredholm runs,
    while pbrt runs in a scratch directory: the path is made absolute when the spec is read."""
    from fredholm import runner

    exe, log = fake_pbrt
    monkeypatch.chdir(exe.parent.parent)
    rel = os.path.join(exe.parent.name, exe.name)
    ad = get(f"pbrt:{rel}")
    assert ad.binary == str(exe) and ad.available() == (True, "")
    ad.replicas = 2
    r = runner.render(ad, Request("interior_sphere", {"width": 4, "height": 4}, "x", spp=4, seed=1))
    assert len(_runs(log)) == 2 and r.moments.mean.shape == (4, 4, 3)


def test_command_scene_and_read_back(fake_pbrt):
    """One request of n samples: REPLICAS runs of ⌈n/R⌉ samples with distinct seeds, each
    `pbrt --spp N --seed S --nthreads T --quiet scene.pbrt` in a scratch directory whose scene file carries the
    same count and seed, maxdepth and film; the image's samplesPerPixel is read back."""
    from fredholm import runner

    exe, log = fake_pbrt
    ad = get(f"pbrt:{exe}")
    assert ad.replicas == pbrt_cmd.REPLICAS == 16
    ad.replicas = 4   # four runs here (each a Python start-up)
    params = {"width": 4, "height": 4}
    r = runner.render(ad, Request("interior_sphere", params, "interior_sphere", spp=16, seed=3))
    runs = _runs(log)
    assert len(runs) == 4
    seeds = []
    for run in runs:
        a = run["argv"][1:]
        assert a[:-1] == ["--spp", "4", "--seed", a[3], "--nthreads", str(os.cpu_count() or 1), "--quiet"]
        assert os.path.basename(a[-1]) == "scene.pbrt" and os.path.dirname(a[-1]) == run["cwd"]
        s = re.search(r'"integer pixelsamples" \[ (\d+) \] "integer seed" \[ (\d+) \]', run["scene"]).groups()
        assert s == ("4", a[3])
        assert '"string filename" [ "image.exr" ]' in run["scene"] and '"bool savefp16" false' in run["scene"]
        seeds.append(int(a[3]))
        assert not os.path.exists(run["cwd"])   # the scratch directory is removed
    assert len(set(seeds)) == 4
    scene = analytic_cases.get("interior_sphere").scene(**params)
    assert r.info["settings"]["maxdepth"] == pb.maxdepth(scene.integrator.max_depth)
    assert r.info["settings"]["read back: samplesPerPixel"] == 4 and r.info["renderer"] == "pbrt"
    assert r.moments.mean.shape == (4, 4, 3) and r.dof is not None and np.all(r.dof == 3)


def test_a_wrong_sample_count_in_the_image_fails_the_render(fake_pbrt, monkeypatch):
    exe, _ = fake_pbrt
    monkeypatch.setenv("FAKE_PBRT_SPP", "3")
    ad = get(f"pbrt:{exe}")
    ad.replicas = 2
    from fredholm import runner
    from fredholm.adapters.cmd import CommandFailed

    with pytest.raises(CommandFailed, match="samplesPerPixel is 3, 4 were asked"):
        runner.render(ad, Request("interior_sphere", {"width": 4, "height": 4}, "x", spp=8, seed=1))


@pytest.mark.slow
def test_compare_judges_pbrt_rows_and_gives_the_reasons(fake_pbrt, monkeypatch, tmp_path, capsys):
    """`fredholm compare --renderer pbrt:PATH`: a translatable row is judged (a stand-in that writes the
    interior sphere's closed form 1/(1 − ρ) = 2 with 1 % noise: no bias detected), one pbrt-v4 cannot express
    (interior_cap: its cap emission) reads not translatable with pbrt.translate's reason."""
    exe, _ = fake_pbrt
    monkeypatch.setenv("FAKE_PBRT_VALUE", "2.0")
    out = tmp_path / "rep"
    rc = cli.main(["compare", "--renderer", f"pbrt:{exe}", "--set", "interior_sphere.rho=0.5",
                   "--set", "interior_sphere.width=8", "--set", "interior_sphere.height=8", "interior_cap",
                   "--counts", "16", "--out", str(out)])
    rep = json.loads((out / "report.json").read_text())
    by = {r["case"]: r for r in rep["runs"]}
    assert by["interior_sphere"]["verdict"] == "no bias detected", by["interior_sphere"]["verdict_text"]
    assert by["interior_cap"]["status"] == "not translatable" and "cap emission" in by["interior_cap"]["reason"]
    assert rc == 0 and rep["renderers"] == ["pbrt"]


def test_real_pbrt_renders_the_interior_sphere():
    """With a pbrt-v4 binary (FREDHOLM_PBRT or PATH): the interior sphere at ρ = 0.5, 8 × 8 pixels, judged by
    compare's judge against its closed form; and at maxdepth 1 (max_depth = 1) the truncated closed form."""
    ad = get("pbrt")
    ok, why = ad.available()
    if not ok:
        pytest.skip(why)
    from fredholm import runner
    from fredholm.gate import Check

    for params in ({"rho": 0.5, "width": 8, "height": 8},
                   {"rho": 0.5, "width": 8, "height": 8, "max_depth": 1, "rr": "off"}):
        out = runner.run(ad, Check("pbrt_sphere", "interior_sphere", params, "f32", 256), 7, 1e-4)
        assert out.status == "ok", out.reason
        assert out.result.verdict == "no bias detected", (params, out.result.as_dict())


def test_probe_cameras_one_run_each(fake_pbrt, monkeypatch):
    """bsdf_furnace (a Lambert sphere): one run per probe camera, each a 2×2-pixel orthographic film with its
    own seed, the probe's value its image's mean; the expected values are the footprints' coverage mix."""
    from fredholm import runner

    exe, log = fake_pbrt
    ad = get(f"pbrt:{exe}")
    ad.replicas = 2
    params = {"bsdf": "lambert", "probes": 2}
    e = ad.expected("bsdf_furnace", params)
    assert e.shape == (1, 4, 3) and np.allclose(e[0, 1], 0.8) and np.allclose(e[0, 2:], 1.0)   # on, beside
    assert np.all((0.8 < e[0, 0]) & (e[0, 0] < 1.0))   # the footprint at the silhouette: the coverage mix
    assert "probe cameras" in ad.model_definition("bsdf_furnace", params)
    r = runner.render(ad, Request("bsdf_furnace", params, "b", spp=8, seed=2))
    runs = _runs(log)
    assert len(runs) == 2 * 4 and r.moments.mean.shape == (1, 4, 3)
    files = [x["scene"] for x in runs]
    assert all('"integer xresolution" [ 2 ] "integer yresolution" [ 2 ]' in f and 'Camera "orthographic"' in f and
               'Shape "trianglemesh"' in f and 'Shape "sphere"' not in f for f in files)
    seeds = [re.search(r'"integer seed" \[ (\d+) \]', f).group(1) for f in files]
    assert len(set(seeds)) == 8   # every camera of every replica draws its own numbers
    assert seeds == [x["argv"][x["argv"].index("--seed") + 1] for x in runs]   # the command's seed is the file's
