"""The notebooks run, small, as a reader runs them: each notebooks/NN_*.py (jupytext percent format) read by
jupytext and executed cell by cell through a real Jupyter kernel (nbclient; the kernel is this interpreter's
ipykernel, chosen explicitly by notebooks/build.py, no network), at FREDHOLM_NOTEBOOK_SCALE = 0.05. A cell
error fails the test with its traceback; the figures each displays are counted and the verdicts it prints are
checked line by line; its HTML page (notebooks/build.py's to_html) is checked to load nothing from the network
and to carry each formula as MathML."""

import re
from html.parser import HTMLParser

import pytest

from notebook_build import HERE, build  # noqa: E402

NOTEBOOKS = build.sources()
FIGURES = {"01_fredholm_equation": 4, "02_furnaces_and_brdfs": 5, "03_spectral_and_time": 7,
           "04_comparing_renderers": 3, "05_is_my_renderer_right": 3}
try:
    import mitsuba  # noqa: F401

    HAVE_MITSUBA = True
except ImportError:
    HAVE_MITSUBA = False
# what a notebook must print (regular expressions, one line each): its verdicts, read as a reader reads them
PRINTS = {
    "01_fredholm_equation": [r"^ρ = 0\.8, max_depth = 4, \d+ spp: L = .* against L_4 = 3\.3616 \(z = [-+]\d"],
    "02_furnaces_and_brdfs": [r"^GGX conductor, α = 0\.3: \d+ probes, max \|z\| = \d", r"energy lost at μ = 1: "],
    "03_spectral_and_time": [r"^against the spectral closed form: .* -> pass$",
                             r"^against the averaged closed form: .* -> rejected$",
                             r"and their ΔE bound: 24 of 24$", r"^motion blur, shutter \[0, 1\]: .* -> pass$",
                             r"^zero-length shutter at t = 0\.37: .* pixels identical to the still render -> pass$",
                             r"^very fast motion, D = 20: .* -> pass$",
                             r"^L_e\(t\) in the moving interior sphere: 6 of 6 shutter lengths pass, .* -> pass$"],
    "04_comparing_renderers": [r"^reference +no bias detected: ", r"^too_bright_1pct +biased: \+",
                               r"^named biased: \['too_bright_1pct'\]$", r"^honest +no bias detected: ",
                               r"^one_percent_bright +biased: \+", r"^no_variance +no bias detected: .*between-pixel",
                               r"^named biased: \['one_percent_bright'\]$"],
    "05_is_my_renderer_right": [r"^wrote .*interior_sphere_rho0\.5\.json",
                                r"^reference +no bias detected: [-+]\d.* % ± .* % \(z = [-+]\d.*, p = .*\); a bias of "
                                r".* would be detected",
                                r"^a bias of 0\.05 % needs about \d+ spp per pixel \(\d+(\.\d)?× the \d+ judged\)"]
    + ([] if HAVE_MITSUBA else [r"^my renderer +biased: \+0\.[3-7]\d\d % ± .* % \(z = \+\d", r"^power against 0\.5 %: "]),
}
# a formula of a markdown cell, as nbconvert's markdown parser delimits them: $$…$$, $…$, \begin{env}…\end{env}
MATH = re.compile(r"(?<!\\)\$\$.*?(?<!\\)\$\$|(?<![$\\])\$.+?(?<![$\\])\$|\\begin\{([a-z]*\*?)\}.*?\\end\{\1\}", re.S)


def formulas(nb) -> int:
    return sum(len(MATH.findall(c.source)) for c in nb.cells if c.cell_type == "markdown")


def remote_loads(page: str) -> list[str]:
    """What a page would fetch from the network: a src/href/data URL starting http(s):// or // on any element
    but a link to follow (<a>), a url(…)/@import of a style, an http(s) URL inside a script."""
    found = []

    class Loads(HTMLParser):
        script = False

        def handle_starttag(self, tag, attrs):
            self.script = tag == "script"
            found.extend(f"<{tag} {k}={v}>" for k, v in attrs
                         if tag != "a" and k in ("src", "href", "data") and v and re.match(r"(https?:)?//", v))

        def handle_endtag(self, tag):
            self.script = False

        def handle_data(self, data):
            if self.script:
                found.extend(re.findall(r"https?://[^\s'\"`)]+", data))

    Loads().feed(page)
    found += re.findall(r"(?:@import\s+|url\(\s*)['\"]?((?:https?:)?//[^'\")\s]+)", page)
    return found


def assert_self_contained(page: str, nb):
    assert not remote_loads(page), remote_loads(page)
    assert "$$" not in page
    assert page.count("<math ") == formulas(nb) > 0      # each formula drawn as MathML, at build time


def test_notebooks_are_found():
    assert [n.stem for n in NOTEBOOKS] == sorted(FIGURES)


def test_notebooks_pair_with_ipynb():
    """Each script declares the pairing jupytext needs so that Jupyter opens it (or its .ipynb) as a notebook."""
    assert 'formats = "ipynb,py:percent"' in (HERE / "jupytext.toml").read_text()
    for nb in NOTEBOOKS:
        assert "#     formats: ipynb,py:percent" in nb.read_text(), nb.name


@pytest.mark.parametrize("nb", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs_in_a_kernel(nb, tmp_path):
    text = nb.read_text()
    assert "format_name: percent" in text and text.count("\n# %%") >= 4  # cells, and no stored outputs
    executed, _ = build.execute(nb, 0.05, tmp_path, timeout=120,
                                extra_env={"FREDHOLM_NOTEBOOK_OUT": str(tmp_path), "OPENBLAS_NUM_THREADS": "1"})
    assert build.figures_of(executed) == FIGURES[nb.stem]          # displayed inline, through the kernel
    assert len(list(tmp_path.glob("*.png"))) == FIGURES[nb.stem]   # and saved under FREDHOLM_NOTEBOOK_OUT
    out = build.stdout_of(executed)
    for pattern in PRINTS.get(nb.stem, []):
        assert re.search(pattern, out, re.M), (pattern, out[-3000:])
    assert_self_contained(build.to_html(executed), executed)   # its page, as make notebooks writes it


def test_a_cell_error_fails(tmp_path):
    """A notebook whose cell raises fails the run, naming the error (the check above can fail)."""
    from nbclient.exceptions import CellExecutionError

    bad = tmp_path / "99_bad.py"
    bad.write_text("# %%\nx = 1\n\n# %%\nraise ValueError('planted cell error')\n")
    with pytest.raises(CellExecutionError, match="planted cell error"):
        build.execute(bad, 0.05, tmp_path, timeout=60)


def test_the_html_check_fails_on_a_page_that_needs_a_cdn():
    """The page check above can fail: nbconvert's stock lab page of a notebook with math loads require.js and
    MathJax from a CDN and leaves the LaTeX as $$…$$; build.to_html's page of the same notebook passes."""
    import nbformat
    from nbconvert import HTMLExporter

    nb = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_markdown_cell("Inline $L = L_e + K L$ and display\n\n$$L_k = L_e \\frac{1 - \\rho^{k+1}}"
                                      "{1 - \\rho}$$\n\nand an environment \\begin{equation}x^2\\end{equation}."),
        nbformat.v4.new_code_cell("print(1)")])
    assert formulas(nb) == 3
    stock, _ = HTMLExporter(template_name="lab").from_notebook_node(nb)
    assert any("require" in u for u in remote_loads(stock)) and any("mathjax" in u for u in remote_loads(stock))
    with pytest.raises(AssertionError):
        assert_self_contained(stock, nb)
    assert_self_contained(build.to_html(nb), nb)
