"""`python -m fredholm.gate.baseline`: write the efficiency baseline (fredholm/gate/efficiency.py) from the quick
plan's checks at K run seeds from efficiency.BASELINE_FIRST_SEED on, without the convergence check. Run it after
a change that legitimately changes a check's σ, and commit the file with the change."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from reference_renderer.files import write_atomic

from . import efficiency, runners


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog=efficiency.COMMAND, description="write the gate's efficiency baseline")
    ap.add_argument("--seeds", type=int, default=efficiency.BASELINE_SEEDS,
                    help=f"how many run seeds (default {efficiency.BASELINE_SEEDS})")
    ap.add_argument("--device", default=None, help="OpenCL device (as fredholm check --device)")
    ap.add_argument("--out", default=str(efficiency.BASELINE), help="the file (default: the committed baseline)")
    a = ap.parse_args(argv)
    if a.seeds < 2:
        print("--seeds: σ's spread needs at least 2 seeds; give --seeds 8", file=sys.stderr)
        return 2
    reps = []
    for s in range(efficiency.BASELINE_FIRST_SEED, efficiency.BASELINE_FIRST_SEED + a.seeds):
        reps.append(runners.run(seed=s, device=a.device, with_convergence=False))
        print(f"seed {s}: {reps[-1]['seconds']:.1f} s", flush=True)
    out = efficiency.baseline(reps)
    write_atomic(Path(a.out), json.dumps(out, indent=1, sort_keys=True) + "\n")
    print(f"{len(out['checks'])} checks written to {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
