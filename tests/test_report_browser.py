"""The reports in a headless browser, as a reader opens them in a 1400 × 900 window: the main table's first row
(the verdict matrix of compare/report, the checks of `fredholm check`) is above the fold, the page does not
scroll sideways, every image loads (naturalWidth > 0), every link of the matrix finds its target and a click
on one opens the folded detail around it. The pages: one built here from a small compare run, the committed
reports/renderers/ and reports/example/ pages, and `fredholm check convex_furnace --out`'s.

Needs Debian's `chromium` (or a `chromium-browser`) on PATH; skipped with one line without it. Each page is one
`chromium --headless --dump-dom` run (a few seconds), with a script appended that writes what it measured into
the DOM it dumps."""

import html
import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from test_report_html import gate_report, small_report

CHROMIUM = next((shutil.which(n) for n in ("chromium", "chromium-browser") if shutil.which(n)), None)
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no chromium or chromium-browser binary on PATH")

REPO = Path(__file__).resolve().parents[1]
WINDOW = (1400, 900)

PROBE = """<script>
window.addEventListener('load', function () {
  var main = document.querySelector('table.matrix, table.checks');
  var first = main && main.tBodies[0] && main.tBodies[0].rows[0];
  var out = {kind: main ? main.className : null, width: innerWidth, height: innerHeight, scrollWidth: document.documentElement.scrollWidth,
             top: main ? main.getBoundingClientRect().top : null,
             firstRowBottom: first ? first.getBoundingClientRect().bottom : null,
             images: Array.prototype.map.call(document.images, function (i) {
               return {alt: i.alt, complete: i.complete, naturalWidth: i.naturalWidth}; }),
             links: [], opened: null};
  var links = main ? main.querySelectorAll('a[href^="#"]') : [];
  Array.prototype.forEach.call(links, function (a) {
    out.links.push([a.getAttribute('href'), !!document.getElementById(a.getAttribute('href').slice(1))]); });
  if (links.length) {   // the last cell's link: its target sits in a folded row detail
    var a = links[links.length - 1], t = document.getElementById(a.getAttribute('href').slice(1));
    var d = t && t.closest('details'), before = d ? d.open : null;
    a.click();
    out.opened = {before: before, after: d ? d.open : null, height: t ? t.getBoundingClientRect().height : 0};
  }
  var pre = document.createElement('pre'); pre.id = 'fh-probe'; pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>"""


def measure(page: Path, tmp_path: Path) -> dict:
    """Open `page` (with PROBE appended) in headless chromium at WINDOW; what the probe measured."""
    probed = tmp_path / f"probed_{page.parent.name}_{page.name}"
    probed.write_text(page.read_text().replace("</body>", PROBE + "</body>"))
    p = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                        "--no-first-run", f"--user-data-dir={tmp_path / 'profile'}",
                        f"--window-size={WINDOW[0]},{WINDOW[1]}", "--virtual-time-budget=5000", "--dump-dom",
                        probed.as_uri()], capture_output=True, text=True, timeout=180)
    m = re.search(r'<pre id="fh-probe">(.*?)</pre>', p.stdout, re.S)
    assert m, f"chromium printed no measurement (exit {p.returncode}): {p.stderr[-2000:]}"
    return json.loads(html.unescape(m.group(1)))


def problems(page: Path, tmp_path: Path) -> list[str]:
    """What a reader at 1400 px would trip over on `page` (empty when nothing)."""
    m = measure(page, tmp_path)
    n_img = page.read_text().count("<img ")
    out = []
    if m["width"] != WINDOW[0]:
        out.append(f"window {m['width']} px wide, not {WINDOW[0]}")
    if m["top"] is None or m["firstRowBottom"] is None:
        out.append("no main table")
    elif m["firstRowBottom"] > m["height"]:
        out.append(f"main table's first row ends at {m['firstRowBottom']:.0f} px, below the fold at {m['height']} px")
    if m["scrollWidth"] > m["width"]:
        out.append(f"scrolls sideways: {m['scrollWidth']} px wide")
    if len(m["images"]) != n_img:
        out.append(f"{len(m['images'])} images in the DOM, {n_img} in the file")
    out += [f"image {i['alt']} did not load" for i in m["images"] if not (i["complete"] and i["naturalWidth"] > 0)]
    out += [f"link {href} has no target" for href, found in m["links"] if not found]
    if m["kind"] == "matrix" and not m["links"]:
        out.append("the matrix has no links to the rows' details")
    if m["links"] and not (m["opened"] and m["opened"]["after"] and m["opened"]["height"] > 0):
        out.append(f"a click on a matrix link did not open its detail: {m['opened']}")
    return out


def test_probe_sees_a_matrix_below_the_fold_and_a_broken_image(tmp_path):
    """The checks can fail: a page with 1000 px above its matrix, a broken image and a dangling link."""
    page = tmp_path / "planted.html"
    page.write_text("<!DOCTYPE html><html><body><div style='height:1000px'></div>"
                    "<img alt='broken' src='data:image/png;base64,AAAA'>"
                    "<table class='matrix'><tbody><tr><td><a href='#nowhere'>x</a></td></tr></tbody></table>"
                    "</body></html>")
    found = problems(page, tmp_path)
    assert any("below the fold" in p for p in found) and any("broken did not load" in p for p in found), found
    assert any("#nowhere has no target" in p for p in found), found


def test_compare_report_in_browser(tmp_path):
    small_report(tmp_path / "r")
    assert problems(tmp_path / "r" / "report.html", tmp_path) == []


@pytest.mark.parametrize("which", ["renderers", "example"])
def test_committed_reports_in_browser(tmp_path, which):
    assert problems(REPO / "reports" / which / "report.html", tmp_path) == []


def test_check_report_in_browser(tmp_path):
    gate_report(tmp_path / "g")
    assert problems(tmp_path / "g" / "report.html", tmp_path) == []
