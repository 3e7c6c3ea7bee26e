"""Progress on stderr for the commands that run longer than a few seconds (render, check, brdfs, bench, report,
compare): tqdm bars, shown only when stderr is a terminal and off with the global ``--quiet``.

Progress is never part of a command's output: stdout, the files written and the exit code are the same with
or without it, and a CI log (stderr not a terminal) gets none of it.
"""

from __future__ import annotations

import sys

_QUIET = False


def set_quiet(quiet: bool) -> None:
    """Turn progress off for this process (``fredholm --quiet`` / ``fredholm SUBCOMMAND --quiet``)."""
    global _QUIET
    _QUIET = bool(quiet)


def enabled() -> bool:
    """True when progress is shown: stderr is a terminal and ``--quiet`` was not given."""
    return not _QUIET and sys.stderr.isatty()


class _Off:
    """The bar when progress is off: accepts every call, shows nothing."""

    n = 0
    total = 0

    def update(self, n: int = 1) -> None:
        pass

    def set_description_str(self, desc: str, refresh: bool = True) -> None:
        pass

    def refresh(self) -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        pass


def bar(total: int, desc: str, unit: str = "it"):
    """A tqdm bar of ``total`` steps on stderr (removed when done), or a silent stand-in when progress is off.
    Use it as a context manager so that an error or Ctrl-C removes it too."""
    if not enabled():
        return _Off()
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, leave=False, file=sys.stderr, dynamic_ncols=True)


def samples(desc: str):
    """(callback, close) for a render's ``progress=callback(done, total)`` (reference_renderer.render): a bar of
    samples per pixel; (None, a no-op) when progress is off."""
    if not enabled():
        return None, lambda: None
    b = bar(1, desc, "spp")

    def cb(done: int, total: int) -> None:
        b.total = total
        b.n = done
        b.refresh()

    return cb, b.close


def checks(total: int, desc: str = "check"):
    """A callback for fredholm.gate.runners.run's ``progress(result)`` over ``total`` checks, and its close;
    (None, a no-op) when progress is off."""
    if not enabled():
        return None, lambda: None
    b = bar(total, desc, "check")

    def cb(res) -> None:
        b.update(1)
        b.set_description_str(f"{desc} {res.check.label}")

    return cb, b.close


def runs(rows: list, renderers: list, desc: str):
    """A callback for fredholm.compare.run's ``progress(run, j)`` (after each render of a row's series), and its
    close; (None, a no-op) when progress is off. The bar counts (row, renderer) runs, in the order compare runs
    them (row by row, each renderer in turn); each render's line (row, renderer, spp, RMSE, seconds) is written
    above it."""
    if not enabled():
        return None, lambda: None
    names = [getattr(a, "name", a) for a in renderers]
    b = bar(len(rows) * len(names), desc, "run")
    order = {(getattr(r, "label", r), n): i for i, (r, n) in
             enumerate((r, n) for r in rows for n in names)}

    def cb(run, j: int) -> None:
        b.n = order.get((run.row.label, run.renderer), b.n)
        b.set_description_str(f"{desc} {run.row.label} {run.renderer}")
        b.write(render_line(run), file=sys.stderr)

    return cb, b.close


def render_line(run) -> str:
    """One render of a compare/report series: row, renderer, samples, RMSE against the expected image, seconds."""
    p = run.points[-1]
    t = p["render_seconds"]
    return (f"  {run.row.label:28s} {run.renderer:28s} {p['spp']:>7d} spp  RMSE {p['metrics']['rmse']:.4g}"
            + (f"  {t:.3g} s" if t else ""))
