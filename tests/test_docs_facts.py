"""The numbers the docs quote about the code, read from the code: a doc that states a count or a threshold
states the code's.

Each fact is (doc file, pattern, function of the code): every match of the pattern in the doc (its groups,
whitespace-insensitive across line breaks) must read the function's value. `test_a_wrong_number_is_caught` plants
an off-by-one in each doc's text and asserts that the fact then fails, so no fact here can pass whatever the doc
says. The BRDF suite's property count needs the suite to run (about 30 s on an idle 2-core machine, once for both
its tests): that fact is slow; the rest cost imports only (about 60 tests in about 10 s, most of it imports).
"""

from __future__ import annotations

import functools
import inspect
import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import pytest

ROOT = Path(__file__).parents[1]
WORDS = {w: i for i, w in enumerate("zero one two three four five six seven eight nine ten eleven twelve thirteen "
                                    "fourteen fifteen sixteen seventeen eighteen nineteen twenty".split())}


def quick_checks() -> int:
    from fredholm.gate import checks
    return len(checks.plan("quick"))


@functools.lru_cache(maxsize=None)   # one suite run for both tests of this fact
def brdf_properties() -> int:
    from fredholm import brdf_suite
    return len(brdf_suite.run(quick=True, seed=1)["results"])


def cases() -> int:
    import analytic_cases
    return len(analytic_cases.CASES)


def report() -> dict:
    return json.loads((ROOT / "reports/renderers/report.json").read_text())


def report_rows() -> int:
    return len(report()["rows"])


def report_tests() -> int:
    return report()["tests"]


def heavy_tail_index() -> float:
    from fredholm import tails
    return tails.HEAVY_TAIL_INDEX


def tail_threshold() -> tuple:
    from fredholm import tails
    return tails.TAIL_SAMPLES, tails.TAIL_FRACTION * 100   # the doc states the fraction in per cent


def gate_alpha() -> float:
    from fredholm.gate import runners
    return inspect.signature(runners.run).parameters["alpha"].default


def full_scale() -> int:
    from fredholm.gate import checks
    return checks.FULL_SCALE


def convergence_counts() -> tuple:
    from fredholm.gate import runners
    return runners.CONVERGENCE_COUNTS[0], runners.CONVERGENCE_COUNTS[-1]


def gate_mutants() -> int:
    from reference_renderer import mutants
    return len(mutants.CATALOGUE)


def brdf_mutants() -> int:
    from brdfs import mutants
    return len(mutants.CATALOGUE)


def calibration_tile() -> int:
    from fredholm import calibration
    return calibration.CAL_TILE_SAMPLES


def rounding_margin() -> int:
    from fredholm import calibration
    return calibration.ROUNDING_MARGIN


def pixel_tile() -> int:
    from fredholm.gate import judging
    return judging.MIN_TILE_SAMPLES


def compare_series() -> tuple:
    from fredholm import compare
    return compare.SERIES + compare.PROBE_SERIES


def replicas() -> tuple:
    from fredholm.adapters import cycles, luxcore
    from fredholm import replicas as r
    assert cycles.REPLICAS == luxcore.REPLICAS == r.DEFAULT_REPLICAS, "the docs state one default for all three"
    return cycles.REPLICAS


def cycles_max_bounces() -> int:
    from fredholm.adapters import cycles
    return cycles.MAX_BOUNCES


@dataclass(frozen=True)
class Fact:
    doc: str
    pattern: str                 # regular expression; its groups are the numbers the doc states
    value: Callable[[], object]  # what the code says: a number, or a tuple for several groups
    slow: bool = False


N = r"(\d+(?:\.\d+)?(?:e-?\d+)?|" + "|".join(WORDS) + ")"   # a number, in digits or in words
FACTS = [
    Fact("docs/ci.md", r"verdict: PASS \(" + N + r" checks, 0 failed", quick_checks),
    Fact("docs/ci.md", r"0 failed; " + N + r" BRDF properties, 0 failed", brdf_properties, slow=True),
    Fact("docs/ci.md", r"renders each quick check with " + N + " times its samples", full_scale),
    Fact("docs/cli.md", r"`--full` \| " + N + " times the samples", full_scale),
    Fact("README.md", N + r" analytic cases", cases),
    Fact("docs/benchmarks.md", r"over " + N + r" cases", cases),
    Fact("README.md", r"on " + N + r" rows", report_rows),
    Fact("README.md", r"any of the " + N + r" rows", report_rows),
    Fact("docs/renderers.md", r"any of the " + N + r" rows", report_rows),
    Fact("reports/README.md", r"LuxCore on " + N + r" rows", report_rows),
    Fact("reports/renderers/README.md", r"over the run's " + N + r" tests", report_tests),
    Fact("README.md", r"tail index is below " + N, heavy_tail_index),
    Fact("reports/README.md", r"tail index is below " + N, heavy_tail_index),
    Fact("docs/statistics.md", r"Below α = " + N, heavy_tail_index),
    Fact("docs/statistics.md", r"A check with α < " + N, heavy_tail_index),
    Fact("docs/statistics.md", r"on the top max\(" + N + ", " + N + r" %\)", tail_threshold),
    Fact("docs/statistics.md", r"budget α = " + N + " is split", gate_alpha),
    Fact("docs/ci.md", r"\(α = " + N + " per run", gate_alpha),
    Fact("docs/statistics.md", r"over N = " + N + "…" + N, convergence_counts),
    Fact("docs/statistics.md", r"The quick gate catches all " + N, gate_mutants),
    Fact("docs/statistics.md", r"The BRDF suite's own " + N + " planted bugs", brdf_mutants),
    Fact("docs/statistics.md", r"tile of at least " + N + " samples per half", calibration_tile),
    Fact("docs/statistics.md", r"within " + N + " rounding floors", rounding_margin),
    Fact("docs/statistics.md", r"fewer than " + N + " samples are", pixel_tile),
    Fact("docs/cli.md", r"\(default " + N + ", " + N + ", " + N + " for camera cases, " + N + ", " + N + ", " + N
         + r" for probe cases\)", compare_series),
    Fact("docs/renderers.md", r"`replicas`, default " + N, replicas),
    Fact("docs/renderers.md", r"\| `replicas=R` \| R independent renders per request, one Blender process \| " + N,
         replicas),
    Fact("docs/renderers.md", r"Settings: `replicas=R` \(" + N + r"\)", replicas),
    Fact("docs/architecture.md", r"adapters render " + N + " by default", replicas),
    Fact("docs/renderers.md", r"unbounded is " + N + " bounces", cycles_max_bounces),
]


def _number(text: str) -> float:
    return float(WORDS[text]) if text in WORDS else float(text)


def mismatches(text: str, fact: Fact) -> list[str]:
    """What the doc's text states against the code's value: one line per disagreeing match (and one when the
    pattern no longer matches, so that a reworded doc drops out of the test loudly, not silently)."""
    want = fact.value()
    want = tuple(float(w) for w in want) if isinstance(want, tuple) else (float(want),)
    found = list(re.finditer(fact.pattern, " ".join(text.split())))
    if not found:
        return [f"{fact.doc}: no text matches {fact.pattern!r}: the doc changed; update the fact here"]
    return [f"{fact.doc}: states {m.group(0)!r}, the code says {want}" for m in found
            if tuple(_number(g) for g in m.groups()) != want]


def _params() -> list:
    """One pytest param per fact, its id the doc and the code's value it states (numbered where a doc states
    the same value twice), slow facts marked."""
    seen: dict = {}
    out = []
    for f in FACTS:
        key = f"{f.doc}-{f.value.__name__}"
        seen[key] = seen.get(key, 0) + 1
        out.append(pytest.param(f, id=key if seen[key] == 1 else f"{key}-{seen[key]}",
                                marks=[pytest.mark.slow] if f.slow else []))
    return out


@pytest.mark.parametrize("fact", _params())
def test_doc_states_the_code(fact):
    assert mismatches((ROOT / fact.doc).read_text(), fact) == []


def _plant(text: str, fact: Fact) -> str:
    """The doc's text with the first number of the fact's first match changed (a digit count plus one, a word
    count the next word)."""
    text = " ".join(text.split())
    m = re.search(fact.pattern, text)
    g = m.group(1)
    wrong = next(w for w, i in WORDS.items() if i == WORDS[g] + 1) if g in WORDS else str(_number(g) + 1)
    return text[:m.start(1)] + wrong + text[m.end(1):]


@pytest.mark.parametrize("fact", _params())
def test_a_wrong_number_is_caught(fact):
    planted = _plant((ROOT / fact.doc).read_text(), fact)
    assert mismatches(planted, fact), f"{fact.doc} passes with a wrong number in it"


def test_a_reworded_doc_is_reported():
    fact = FACTS[0]
    assert "no text matches" in mismatches("verdict: PASS", fact)[0]


# -- the defaults docs/cli.md's option tables state, against the parser's and the plugin's

ROW_DEFAULT = re.compile(r"^\| `(--[\w-]+)[^`]*` \|.*?\(default (\d+(?:\.\d+)?(?:e-?\d+)?)\)", re.M)


def cli_default_mismatches(text: str) -> tuple[int, list[str]]:
    """(rows compared, disagreements) between the '(default N)' of each option row of docs/cli.md and the
    default the parser (per `fredholm SUBCOMMAND` section) or the plugin's OPTIONS give. Options whose parser
    default is None (resolved later, in the command) are not compared here."""
    import argparse

    from fredholm import cli, pytest_plugin
    subs = next(a.choices for a in cli.build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    parts = re.split(r"^## (.+)$", text, flags=re.M)
    compared, problems = 0, []
    for title, body in zip(parts[1::2], parts[2::2]):
        m = re.fullmatch(r"`fredholm (\w+)`", title.strip())
        if m and m.group(1) in subs:
            defaults = {o: a.default for a in subs[m.group(1)]._actions for o in a.option_strings}
        elif title.strip() == "The pytest plugin":
            defaults = {o: d for o, _, d, _ in pytest_plugin.OPTIONS}
        else:
            continue
        for flag, stated in ROW_DEFAULT.findall(body):
            code = defaults.get(flag)
            if code is None:
                continue
            compared += 1
            if float(code) != float(stated):
                problems.append(f"{title.strip()}: {flag} documented with default {stated}, the code's is {code}")
    return compared, problems


def test_cli_doc_defaults_are_the_code_defaults():
    compared, problems = cli_default_mismatches((ROOT / "docs/cli.md").read_text())
    assert compared >= 6 and problems == []


def test_a_wrong_cli_default_is_caught():
    text = (ROOT / "docs/cli.md").read_text()
    planted = text.replace("the family-wise false-alarm budget of the run (default 1e-3)",
                           "the family-wise false-alarm budget of the run (default 1e-2)", 1)
    assert planted != text
    assert len(cli_default_mismatches(planted)[1]) == 1


# -- the word budgets of the pages a newcomer reads first (issue 25: definitions, not a lab notebook)

BUDGETS = {"README.md": 2500, "docs/renderers.md": 3000}


def over_budget(texts: dict[str, str]) -> list[str]:
    """The pages over their budget, in words as `wc -w` counts them (runs of non-whitespace)."""
    return [f"{doc}: {len(t.split())} words, budget {BUDGETS[doc]}: move evidence beside the run that produced it"
            for doc, t in texts.items() if len(t.split()) > BUDGETS[doc]]


def test_pages_keep_their_word_budgets():
    assert over_budget({d: (ROOT / d).read_text() for d in BUDGETS}) == []


def test_a_page_over_budget_is_caught():
    text = (ROOT / "docs/renderers.md").read_text()
    assert over_budget({"docs/renderers.md": text + " word" * (BUDGETS["docs/renderers.md"] + 1 - len(text.split()))})
