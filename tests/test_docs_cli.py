"""docs/cli.md and docs/cases.md stay true to the code: every subcommand and flag of the parser, every option of
the pytest plugin and every analytic case (with each of its parameters) has its place there, and every flag the
tables name exists."""

import argparse
import re
from pathlib import Path

import pytest

import analytic_cases
from fredholm import cli, pytest_plugin

DOCS = Path(__file__).parents[1] / "docs"
PLUGIN_EXTRA = ("--fredholm-bsdf-source", "--fredholm-only")   # added by pytest_addoption beside OPTIONS


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _flags(parser: argparse.ArgumentParser) -> set[str]:
    """The long option strings of a subcommand (its -h/--help left out)."""
    return {s for a in parser._actions if not isinstance(a, argparse._HelpAction)
            for s in a.option_strings if s.startswith("--")}


def _sections(text: str) -> dict[str, str]:
    """The text under each `## ` heading, by heading."""
    parts = re.split(r"^## (.+)$", text, flags=re.M)
    return {parts[i].strip(): parts[i + 1] for i in range(1, len(parts), 2)}


def _mentions(section: str, flag: str) -> bool:
    return re.search(r"(?<![\w-])" + re.escape(flag) + r"(?![\w-])", section) is not None


def _table_flags(section: str) -> set[str]:
    """The flags that a section's table rows name in their first cell."""
    out = set()
    for line in section.splitlines():
        if line.startswith("| `"):
            out |= set(re.findall(r"--[a-z][a-z0-9-]*", line.split(" | ")[0]))
    return out


def cli_doc_problems(text: str, parser: argparse.ArgumentParser) -> list[str]:
    """What docs/cli.md (as `text`) misses or names wrongly for `parser`."""
    sections, problems = _sections(text), []
    for name, sub in _subcommands(parser).items():
        section = sections.get(f"`fredholm {name}`")
        if section is None:
            problems.append(f"no section `fredholm {name}`")
            continue
        flags = _flags(sub)
        problems += [f"fredholm {name}: {f} not documented" for f in sorted(flags) if not _mentions(section, f)]
        problems += [f"fredholm {name}: {f} documented but not a flag" for f in sorted(_table_flags(section) - flags)]
    plugin = sections.get("The pytest plugin", "")
    options = {o for o, *_ in pytest_plugin.OPTIONS} | set(PLUGIN_EXTRA)
    problems += [f"pytest plugin: {o} not documented" for o in sorted(options) if not _mentions(plugin, o)]
    problems += [f"pytest plugin: {o} documented but not an option" for o in sorted(_table_flags(plugin) - options)]
    return problems


def test_cli_doc_lists_every_subcommand_and_flag():
    problems = cli_doc_problems((DOCS / "cli.md").read_text(), cli.build_parser())
    assert not problems, "docs/cli.md: " + "; ".join(problems)


@pytest.mark.parametrize("cut", ["--no-brdfs", "--samples", "--fredholm-seed", "## `fredholm devices`"])
def test_cli_doc_check_fails_on_a_missing_flag(cut):
    # the check above can fail: remove one flag's (or a section's) mentions and it is reported
    text = (DOCS / "cli.md").read_text().replace(f"`{cut}", "`").replace(cut, "")
    assert cli_doc_problems(text, cli.build_parser())


def test_cli_doc_check_fails_on_an_undocumented_parser_flag():
    parser = cli.build_parser()
    _subcommands(parser)["merge"].add_argument("--planted-flag")
    assert cli_doc_problems((DOCS / "cli.md").read_text(), parser) == ["fredholm merge: --planted-flag not documented"]


def case_doc_problems(text: str) -> list[str]:
    """What docs/cases.md (as `text`) misses: a section per case, each parameter named in it."""
    sections, problems = _sections(text), []
    for name, case in analytic_cases.CASES.items():
        section = sections.get(f"`{name}`")
        if section is None:
            problems.append(f"no section `{name}`")
            continue
        problems += [f"{name}: parameter {p} not documented" for p in case.PARAMETERS
                     if f"`{p}`" not in section]
    return problems


def test_cases_doc_has_every_case_and_parameter():
    problems = case_doc_problems((DOCS / "cases.md").read_text())
    assert not problems, "docs/cases.md: " + "; ".join(problems)


def test_cases_doc_check_fails_on_a_missing_case():
    text = (DOCS / "cases.md").read_text().replace("## `mesh_furnace`", "## mesh furnace")
    assert case_doc_problems(text) == ["no section `mesh_furnace`"]


def renderer_doc_problems(text: str, help_text: str, kinds) -> list[str]:
    """Every adapter kind of the registry (`fredholm.adapters.REGISTRY`) is named as `KIND` or `KIND:...` in
    docs/cli.md's --renderer row and in the CLI's --renderer help."""
    row = next((line for line in text.splitlines() if line.startswith("| `--renderer SPECS` | required")), "")
    problems = []
    for kind in kinds:
        pat = r"(?<![\w-])" + re.escape(kind) + r"(?=[:\[`,\s)]|$)"
        if not re.search(r"`" + pat, row):
            problems.append(f"docs/cli.md: --renderer does not list {kind}")
        if not re.search(pat, help_text):
            problems.append(f"--renderer help does not list {kind}")
    return problems


def _renderer_help() -> str:
    sub = _subcommands(cli.build_parser())["compare"]
    return next(a.help for a in sub._actions if "--renderer" in a.option_strings)


def test_every_adapter_kind_is_in_the_renderer_docs():
    from fredholm import adapters

    assert not renderer_doc_problems((DOCS / "cli.md").read_text(), _renderer_help(), adapters.REGISTRY)


def test_renderer_doc_check_fails_on_a_missing_kind():
    text = (DOCS / "cli.md").read_text().replace("`cycles[:KEY=VALUE...]`", "")
    assert renderer_doc_problems(text, _renderer_help(), ["cycles"]) == ["docs/cli.md: --renderer does not list cycles"]
    assert renderer_doc_problems((DOCS / "cli.md").read_text(), "reference, exr:DIR", ["cycles"]) == [
        "--renderer help does not list cycles"]
