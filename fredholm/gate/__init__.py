"""The statistical correctness gate (`fredholm check`, `make check`).

Each check renders one analytic case (analytic_cases/) at one setting and precision and judges it against the
case's float64 closed form with tests that can fail: a whole-image z-test of the mean, per-pixel tests under a
Holm–Šidák step-down, failure on any NaN or Inf sample, and a tail index of the samples (below 2.5 the check is
heavy-tailed, not biased, and fails). Each check is rendered as two independent halves whose disagreement gives
the run's variance calibration. One family-wise false-alarm budget α (1e-3 by default) is split by Šidák over
all the tests of a run (two per judged channel of each check, the variance calibration and the convergence
check). Each check reports the smallest relative bias its whole-image test detects with probability 0.9 at its
sample count. The convergence check fits the slope of log RMSE against log N for the interior sphere over
independent seeds: −½ for an unbiased Monte Carlo estimator; a plateau (slope above −0.4) means bias. The
RGB-versus-spectral comparison (``rgb_vs_spectral``) is a report row, not a check.

By concept:

- checks.py — the plan: `Check` rows keyed by label (QUICK, FULL_EXTRA, `plan`) and `check_seed`, the seed of
  every render of a run from the run's seed, a label and the render's number in that label's series (used by
  the gate, the pytest plugin and compare);
- judging.py — `judge` (a render against the closed form, normal or Student t) and its `Result`;
- runners.py — `run` (the plan on the reference tracer, here or on a Dask cluster), `queue_check` and
  `run_check` (one check), `convergence` / `convergence_slope` (also the pytest plugin's), `rgb_vs_spectral`;
- efficiency.py — the efficiency family: each check's per-sample σ against the committed baseline
  (efficiency_baseline.json, written by baseline.py: `python -m fredholm.gate.baseline`), "efficiency regressed
  ×r" beyond FACTOR;
- outputs.py — check.md (`markdown`), the CI log (`console`), JUnit XML (`junit`);
- cli.py — `fredholm check` (`check_run_args`, `main`).

The statistics themselves (Šidák, Holm–Šidák, z, p, Welch–Satterthwaite, detectable bias, power) are
fredholm/stats.py's.
"""

from ..stats import Z_POWER, holm_sidak, satterthwaite
from .checks import FULL_EXTRA, FULL_SCALE, QUICK, Check, check_seed, plan
from .cli import check_run_args, main
from .judging import MIN_TILE_SAMPLES, Result, judge, judged_channels, tests_per_case, tests_per_check
from .outputs import calibration_short, console, junit, markdown
from .runners import (CONVERGENCE, CONVERGENCE_CASE, CONVERGENCE_COUNTS, CONVERGENCE_PARAMS, CONVERGENCE_SLOPES,
                      Queued, convergence, convergence_slope, queue_check, rgb_vs_spectral, run, run_check)

__all__ = ["Z_POWER", "holm_sidak", "satterthwaite", "FULL_EXTRA", "FULL_SCALE", "QUICK", "Check", "check_seed",
           "plan", "check_run_args", "main", "MIN_TILE_SAMPLES", "Result", "judge", "judged_channels",
           "tests_per_case", "tests_per_check", "calibration_short", "console", "junit", "markdown",
           "CONVERGENCE", "CONVERGENCE_CASE", "CONVERGENCE_COUNTS", "CONVERGENCE_PARAMS", "CONVERGENCE_SLOPES",
           "Queued", "convergence", "convergence_slope", "queue_check", "rgb_vs_spectral", "run", "run_check"]
