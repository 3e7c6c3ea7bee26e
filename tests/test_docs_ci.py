"""docs/ci.md and the workflow file stay true to the code: their commands parse, their options exist."""

import re
import shlex
from pathlib import Path

import pytest

from fredholm import cli, pytest_plugin

DOCS = Path(__file__).parents[1] / "docs"
WORKFLOW = DOCS / "github-actions-fredholm.yml"


def _commands(text: str, word: str) -> list[list[str]]:
    """Shell commands in `text` that start with `word` (folded `>-` YAML blocks joined)."""
    text = re.sub(r">-\n((?:\s{10,}.*\n)+)", lambda m: " ".join(m.group(1).split()) + "\n", text)
    out = []
    for line in text.splitlines():
        line = line.strip().removeprefix("- ").removeprefix("run: ").strip()
        if line.startswith(word + " "):
            out.append(shlex.split(line)[1:])
    return out


def test_workflow_fredholm_commands_parse():
    cmds = _commands(WORKFLOW.read_text(), "fredholm")
    assert cmds and cmds[0][0] == "check"
    for argv in cmds:
        args = cli.build_parser().parse_args(argv)
        assert args.junit and Path(args.junit).parent == Path(args.out)


@pytest.mark.parametrize("doc", [DOCS / "ci.md", WORKFLOW], ids=lambda p: p.name)
def test_documented_plugin_options_exist(doc):
    known = {o for o, *_ in pytest_plugin.OPTIONS} | {"--fredholm-bsdf-source", "--fredholm-only"}
    used = set(re.findall(r"--fredholm-[a-z-]+", doc.read_text()))
    assert used and used <= known, used - known


def test_exit_codes_documented():
    text = (DOCS / "ci.md").read_text()
    for code in ("| 0 |", "| 1 |", "| 2 |", "| 3 |"):
        assert code in text
