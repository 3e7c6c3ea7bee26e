"""`fredholm check`: the command line of the gate (its options are in fredholm/cli.py)."""

from __future__ import annotations

import json
from pathlib import Path

from reference_renderer.errors import InputError
from reference_renderer.files import write_atomic as write

from .. import cluster, progress
from ..stats import sidak_level
from . import runners
from .checks import plan
from .outputs import console, html, junit, markdown


def check_run_args(args) -> Path:
    """The options every statistical run shares (--alpha, --seed, --out); returns the output directory."""
    if not 0 < args.alpha < 1:
        raise InputError("--alpha", f"{args.alpha} is outside (0, 1)", "give a false-alarm budget such as 1e-3")
    if not 0 <= args.seed < 2 ** 32:
        raise InputError("--seed", f"{args.seed} is outside [0, 2^32)", "give a non-negative 32-bit seed")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError("--out", f"{out} is a file", "give a directory")
    return out


def main(args) -> int:
    out = check_run_args(args)
    for opt in ("json", "junit"):
        v = getattr(args, opt, None)
        # the directory must exist, or be the --out directory, which the run creates
        if v and not Path(v).resolve().parent.is_dir() and Path(v).resolve().parent != out.resolve():
            raise InputError(f"--{opt}", f"directory of {v!r} does not exist", "create it or choose another path")
    mode = "full" if args.full else "quick"
    plan(mode, args.cases)  # validates the case names before rendering anything
    with_brdfs = not args.no_brdfs and not args.cases
    # one family-wise budget for the run: α/2 (Šidák) for the analytic cases and for the BRDF suite each
    a_half = sidak_level(args.alpha, 2) if with_brdfs else args.alpha
    session = cluster.session_of(args, progress=progress.enabled())
    cb, close = progress.checks(len(plan(mode, args.cases)), "fredholm check")
    try:
        rep = runners.run(args.seed, a_half, args.device, mode=mode, cases=args.cases or None, cluster=session,
                          progress=cb)
        if session is not None:
            rep["cluster"] = {**session.capacity.as_dict(), "wall_seconds": rep["seconds"]}
    finally:
        close()
        if session is not None:
            session.close()
    rep["alpha_run"] = args.alpha
    md = markdown(rep)
    if with_brdfs:
        from .. import brdf_suite   # OpenCL, only when the BRDF suite runs

        brep = brdf_suite.run(quick=(mode == "quick"), seed=args.seed, alpha=a_half, plots=out / "brdf_plots")
        rep["brdfs"] = {k: brep[k] for k in ("passed", "alpha", "seconds", "results", "plots")}
        rep["passed"] = rep["passed"] and brep["passed"]
        md += "\n## BRDF property suite\n\n" + brdf_suite.table(brep) + "\n"
        md += f"\nOverall verdict (cases and BRDFs, family-wise α = {args.alpha:g}): " \
              f"**{'PASS' if rep['passed'] else 'FAIL'}**\n"

    write(out / "check.json", json.dumps(rep, indent=2))
    write(out / "check.md", md)
    plots = {Path(f).name: Path(f).read_bytes() for f in rep.get("brdfs", {}).get("plots", []) if Path(f).is_file()}
    write(out / "report.html", html(rep, plots))
    if args.json:
        write(Path(args.json), json.dumps(rep, indent=2))
    if args.junit:
        write(Path(args.junit), junit(rep))
    print(console(rep))
    print(f"report: {out / 'report.html'}, {out / 'check.md'}, {out / 'check.json'}"
          + (f", JUnit: {args.junit}" if args.junit else ""))
    return 0 if rep["passed"] else 1
