"""Run the notebooks through a real Jupyter kernel; write executed notebooks, HTML and an index.

    python notebooks/build.py [--scale S] [--out reports/notebooks] [--pair] [NOTEBOOK.py ...]

The jupytext percent scripts notebooks/NN_*.py are the source of truth. Each is read with jupytext, executed
cell by cell by nbclient in an IPython kernel, and written to OUT/NN_*.ipynb (with its outputs) and OUT/NN_*.html
(nbconvert's lab HTML, self-contained: figures inline as base64 PNG, the LaTeX of the markdown cells as MathML
written at build time by latex2mathml, no script or style from a CDN; one file per notebook, nothing beside it);
OUT/index.html links them with the scale and the time each took.

`--pair` also writes notebooks/NN_*.ipynb without outputs, paired with the .py by jupytext (notebooks/jupytext.toml
and each script's `formats: ipynb,py:percent`), so that `jupyter lab notebooks/` opens both files as the same
notebook and saves edits to both. jupytext's contents manager refuses (HTTP 400, "… .ipynb is more recent than
… .py") a pair whose .ipynb is newer than its .py unless both hold the same notebook; the pairing writes the
.ipynb exactly as jupytext reads the .py (the kernelspec included: it is in each script's header) and gives it the
.py's modification time, as `jupytext --use-source-timestamp` does, so both rules hold.

The kernel is this interpreter (`sys.executable -m ipykernel_launcher`), from a kernelspec written to a private
directory: a user's own `python3` kernelspec, pointing at another environment, is never picked. The kernel gets
FREDHOLM_NOTEBOOK_SCALE (the notebooks' sample counts are scaled by it) and FREDHOLM_NOTEBOOK_STATIC = 1 (the
sliders of notebooks 1 and 2 become their static figures: a batch run has no widget front end).
"""

from __future__ import annotations

import argparse
import html
import json
import os
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
KERNEL = "fredholm-venv"


def sources() -> list[Path]:
    return sorted(HERE.glob("[0-9][0-9]_*.py"))


def kernel_manager(kernel_dir: Path):
    """A KernelManager whose only kernelspec is this interpreter's ipykernel."""
    from jupyter_client import KernelManager
    from jupyter_client.kernelspec import KernelSpecManager

    spec = kernel_dir / KERNEL
    spec.mkdir(parents=True, exist_ok=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": f"Python ({sys.executable})", "language": "python"}))
    return KernelManager(kernel_name=KERNEL, kernel_spec_manager=KernelSpecManager(kernel_dirs=[str(kernel_dir)]))


def read(path: Path):
    """The notebook of a percent script, as jupytext (and so JupyterLab) reads it: its header names the kernelspec
    (python3, the kernel of the Jupyter that opens it)."""
    import jupytext

    return jupytext.read(path)


def execute(path: Path, scale: float, cwd: Path, timeout: int = 600, extra_env: dict | None = None):
    """Execute one notebook through a kernel. Returns (the executed notebook, seconds). A cell error raises
    nbclient.exceptions.CellExecutionError naming the cell and the traceback."""
    from nbclient import NotebookClient

    nb = read(path)
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}   # the kernel's own inline backend
    env.update({"FREDHOLM_NOTEBOOK_SCALE": f"{scale:g}", "FREDHOLM_NOTEBOOK_STATIC": "1",
                "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))})
    env.update(extra_env or {})
    with tempfile.TemporaryDirectory(prefix="fredholm-kernels-") as kd:
        client = NotebookClient(nb, km=kernel_manager(Path(kd)), timeout=timeout, allow_errors=False,
                                resources={"metadata": {"path": str(cwd)}})
        t = time.perf_counter()
        client.execute(env=env, cwd=str(cwd))
        seconds = time.perf_counter() - t
    return nb, seconds


def stdout_of(nb) -> str:
    """Everything the cells printed, in order."""
    return "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
                   if o.get("output_type") == "stream" and o.get("name") == "stdout")


def figures_of(nb) -> int:
    """The number of figures the cells displayed (image/png outputs)."""
    return sum("image/png" in o.get("data", {}) for c in nb.cells if c.cell_type == "code"
               for o in c.get("outputs", []))


def title_of(nb) -> str:
    for c in nb.cells:
        if c.cell_type == "markdown":
            for line in c.source.splitlines():
                if line.startswith("# "):
                    return line[2:].strip()
    return ""


# nbconvert's lab page without what it fetches from a CDN: require.js (only the widget manager uses it), MathJax
# (the math is MathML already), mermaid (no diagrams here) and the widget manager (the sliders are static here)
OFFLINE_TEMPLATE = """{%- extends 'index.html.j2' -%}
{%- block html_head_js_requirejs -%}{%- endblock html_head_js_requirejs -%}
{% block jupyter_widgets %}{% endblock jupyter_widgets %}
{%- block html_head_js_mathjax -%}{%- endblock html_head_js_mathjax -%}
{%- block html_head_js_mermaidjs -%}{%- endblock html_head_js_mermaidjs -%}
"""


def mathml(tex: str, display: str = "inline") -> str:
    """A LaTeX formula as MathML (latex2mathml), which browsers draw without a script."""
    from latex2mathml.converter import convert

    return convert(tex, display=display)


def html_exporter():
    """nbconvert's HTMLExporter (lab template, images embedded) whose pages need nothing from the network: the
    markdown cells' $…$, $$…$$ and \\begin{…} math become MathML as they are rendered (nbconvert's own math parser
    finds them; only the renderer of a formula is replaced) and the template drops the CDN scripts."""
    from jinja2 import DictLoader, pass_context
    from nbconvert import HTMLExporter
    from nbconvert.filters.markdown_mistune import IPythonRenderer, MarkdownWithMath

    class MathMLRenderer(IPythonRenderer):
        def block_math(self, body: str) -> str:
            return mathml(body, "block")

        def inline_math(self, body: str) -> str:
            return mathml(body)

        def latex_environment(self, name: str, body: str) -> str:
            return mathml(f"\\begin{{{name}}}{body}\\end{{{name}}}", "block")

    class OfflineHTMLExporter(HTMLExporter):
        @pass_context
        def markdown2html(self, context, source):   # HTMLExporter.markdown2html with the MathML renderer
            cell = context.get("cell", {})
            renderer = MathMLRenderer(
                escape=False, attachments=cell.get("attachments", {}), embed_images=self.embed_images,
                path=context.get("resources", {}).get("metadata", {}).get("path", ""),
                anchor_link_text=self.anchor_link_text, exclude_anchor_links=self.exclude_anchor_links,
                **self.lexer_options)
            return MarkdownWithMath(renderer=renderer).render(source)

    return OfflineHTMLExporter(template_name="lab", template_file="offline.html.j2", embed_images=True,
                               extra_loaders=[DictLoader({"offline.html.j2": OFFLINE_TEMPLATE})])


def to_html(nb) -> str:
    body, _ = html_exporter().from_notebook_node(nb)
    return body


def pair(scripts: list[Path] | None = None) -> list[Path]:
    """Write NN_*.ipynb beside each script (default: notebooks/NN_*.py), without outputs: the notebook jupytext
    reads from the script, with the script's modification time (`jupytext --use-source-timestamp`), so that
    jupytext's contents manager opens either file (see the module's docstring). The scripts are not touched."""
    import jupytext

    out = []
    for src in scripts or sources():
        dst = src.with_suffix(".ipynb")
        jupytext.write(read(src), dst, fmt="ipynb")
        st = src.stat()
        os.utime(dst, ns=(st.st_atime_ns, st.st_mtime_ns))
        out.append(dst)
    return out


def index_html(entries: list[dict], scale: float) -> str:
    rows = "\n".join(
        f'<tr><td><a href="{html.escape(e["html"])}">{html.escape(e["title"])}</a></td>'
        f'<td><code>notebooks/{html.escape(e["source"])}</code></td><td>{e["seconds"]:.0f} s</td>'
        f'<td>{e["figures"]}</td><td>{e["kib"]:.0f} KiB</td></tr>' for e in entries)
    return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>fredholm notebooks</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto}}td,th{{padding:.2em .8em;text-align:left}}</style>
</head><body>
<h1>fredholm notebooks, executed</h1>
<p>Each page is a notebook of <code>notebooks/</code> run through a Jupyter kernel by <code>make notebooks</code>
at <code>FREDHOLM_NOTEBOOK_SCALE = {scale:g}</code> (every sample count scaled by it: the noise in the figures is
that of the scale), its figures inline. The sliders of notebooks 1 and 2 appear as their static figures here; open
the notebooks in JupyterLab (<code>jupyter lab notebooks/</code>) to move them.</p>
<table><tr><th>notebook</th><th>source</th><th>run time</th><th>figures</th><th>page</th></tr>
{rows}
</table></body></html>
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("notebooks", nargs="*", type=Path)
    ap.add_argument("--scale", type=float, default=float(os.environ.get("FREDHOLM_NOTEBOOK_SCALE", "1")))
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "notebooks")
    ap.add_argument("--pair", action="store_true", help="also write notebooks/NN_*.ipynb (no outputs)")
    a = ap.parse_args(argv)
    a.out = a.out.resolve()   # the kernel runs in OUT/figures: FREDHOLM_NOTEBOOK_OUT must be absolute
    if not a.scale > 0:
        print(f"--scale: {a.scale} is not positive; give e.g. --scale 0.25", file=sys.stderr)
        return 2
    if a.pair:
        for p in pair():
            print(f"paired {p}")
    a.out.mkdir(parents=True, exist_ok=True)
    figs = a.out / "figures"   # the notebooks' FREDHOLM_NOTEBOOK_OUT (PNG copies, report files): not committed
    figs.mkdir(exist_ok=True)
    entries = []
    for src in [p.resolve() for p in a.notebooks] or sources():
        print(f"running {src.name} at scale {a.scale:g} ...", flush=True)
        nb, seconds = execute(src, a.scale, figs, extra_env={"FREDHOLM_NOTEBOOK_OUT": str(figs)})
        import nbformat

        nbformat.write(nb, a.out / f"{src.stem}.ipynb")
        page = a.out / f"{src.stem}.html"
        page.write_text(to_html(nb), encoding="utf-8")
        entries.append({"source": src.name, "html": page.name, "title": title_of(nb), "seconds": seconds,
                        "figures": figures_of(nb), "kib": page.stat().st_size / 1024})
        print(f"  {seconds:.1f} s, {entries[-1]['figures']} figures, {page} "
              f"({entries[-1]['kib']:.0f} KiB)", flush=True)
    if not a.notebooks:
        (a.out / "index.html").write_text(index_html(entries, a.scale), encoding="utf-8")
        print(f"index: {a.out / 'index.html'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
