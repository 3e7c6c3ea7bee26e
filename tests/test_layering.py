"""The import graph of fredholm's four packages, read from the source (docs/architecture.md, "Layers").

The packages form layers, each importing only those below it:

    reference_renderer  <  brdfs  <  analytic_cases  <  fredholm

and no set of modules imports one another in a cycle, whether the imports sit at the top of a module or inside a
function (a function-level import that closes a cycle only hides it). No module imports a private name (_name)
from another module, except its own package's private submodules (`from . import _params`)."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("reference_renderer", "brdfs", "analytic_cases", "fredholm")


def modules() -> dict[str, Path]:
    out = {}
    for pkg in LAYERS:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            parts = f.relative_to(ROOT).with_suffix("").parts
            out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = f
    return out


MODS = modules()


def _package_of(mod: str) -> str:
    return mod if MODS[mod].name == "__init__.py" else mod.rpartition(".")[0]


def _known(name: str) -> str | None:
    """The project module that `import name` loads (the longest known prefix), or None for outside modules."""
    while name and name not in MODS:
        name = name.rpartition(".")[0]
    return name or None


def imports(mod: str) -> list[tuple[str, str, int]]:
    """(imported project module, imported name or '', line) for every import statement anywhere in `mod`."""
    out = []
    for node in ast.walk(ast.parse(MODS[mod].read_text())):
        if isinstance(node, ast.Import):
            out += [(m, "", node.lineno) for a in node.names if (m := _known(a.name))]
        elif isinstance(node, ast.ImportFrom) and node.module != "__future__":
            base = node.module or ""
            if node.level:
                pkg = _package_of(mod)
                for _ in range(node.level - 1):
                    pkg = pkg.rpartition(".")[0]
                base = pkg + ("." + base if base else "")
            for a in node.names:
                sub = f"{base}.{a.name}"
                target = sub if sub in MODS else _known(base)
                if target:
                    out.append((target, "" if sub in MODS else a.name, node.lineno))
    return out


GRAPH = {m: imports(m) for m in MODS}


def test_the_graph_is_read():
    """The reader sees the imports it must see (a test of the test: an empty graph would pass everything)."""
    assert any(t.startswith("fredholm.gate") for t, _, _ in GRAPH["fredholm.cli"])   # inside a function
    assert any(t == "reference_renderer.errors" for t, _, _ in GRAPH["fredholm.options"])
    assert len(MODS) > 60 and sum(len(v) for v in GRAPH.values()) > 300


def test_packages_import_only_the_layers_below():
    rank = {p: i for i, p in enumerate(LAYERS)}
    bad = [f"{m}:{line} imports {t}" for m, edges in GRAPH.items() for t, _, line in edges
           if rank[t.split(".")[0]] > rank[m.split(".")[0]]]
    assert not bad, "imports against the layers reference_renderer < brdfs < analytic_cases < fredholm:\n" + \
        "\n".join(bad)


def test_no_import_cycle():
    """Tarjan's strongly connected components of the module graph: every component is a single module."""
    succ = {m: sorted({t for t, _, _ in edges if t != m}) for m, edges in GRAPH.items()}
    index, low, stack, on, cycles, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in succ[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while (w := stack.pop()) != v:
                on.discard(w)
                comp.append(w)
            on.discard(v)
            if comp:
                cycles.append(sorted(comp + [v]))

    for m in succ:
        if m not in index:
            visit(m)
    assert not cycles, f"import cycles: {cycles}"


def test_no_private_name_crosses_a_module():
    bad = []
    for m, edges in GRAPH.items():
        for t, name, line in edges:
            private_module = t.rpartition(".")[2].startswith("_") and _package_of(m) != t.rpartition(".")[0]
            if (name.startswith("_") or private_module) and t != m:
                bad.append(f"{m}:{line} imports {name or t} from {t}")
    assert not bad, "private names imported across modules:\n" + "\n".join(bad)


def _cycle_finder_catches(graph: dict[str, list[str]]) -> bool:
    saved = dict(GRAPH)
    try:
        GRAPH.clear()
        GRAPH.update({m: [(t, "", 0) for t in ts] for m, ts in graph.items()})
        test_no_import_cycle()
    except AssertionError:
        return True
    finally:
        GRAPH.clear()
        GRAPH.update(saved)
    return False


def test_a_planted_cycle_is_caught():
    assert _cycle_finder_catches({"fredholm.a": ["fredholm.b"], "fredholm.b": ["fredholm.c"],
                                  "fredholm.c": ["fredholm.a"]})
    assert not _cycle_finder_catches({"fredholm.a": ["fredholm.b"], "fredholm.b": ["fredholm.c"], "fredholm.c": []})
