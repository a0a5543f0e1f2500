"""The reproduction report and the honest RMSE table (issue 13, items 7 and 8), without dolfin:
`reproduce --quick` reuses a cached run whose RMSEs the test chooses.

- report.html is valid HTML (a strict parser: every element closed in order, no stray end tag,
  attributes quoted), self-contained (no external URL), and every rendered figure is embedded as a
  PNG with the paper's caption; the RMSE table and the run's metadata are in it;
- the table names the restriction we use and says "paper's restriction unknown" for every quantity;
  `--check` exits 1 exactly when a quantity is outside the bound justified for the preset.
- in a real browser (headless Chromium, installed by `make test`'s set-up; skipped where it is
  absent, e.g. inside the image): every embedded figure decodes at the PNG's own size, and a
  screenshot of the page shows the table's text and the figures' colours."""
import base64
import csv
import html
import json
import re
import shutil
import struct
import subprocess
import sys
from html.parser import HTMLParser

import numpy as np
import pytest

from alefsi.pipeline.runcache import RunCache

VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "track",
        "wbr"}


class StrictHTML(HTMLParser):
    """Collects errors instead of guessing: unclosed, misnested or stray tags, unquoted attributes."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.stack, self.errors, self.images, self.captions, self.doctype = [], [], [], [], False
        self._cap = None

    def handle_decl(self, decl):
        self.doctype |= decl.lower() == "doctype html"

    def handle_starttag(self, tag, attrs):
        raw = self.get_starttag_text()
        for name, value in attrs:
            if value is not None and not re.search(rf'\b{name}\s*=\s*"', raw):
                self.errors.append(f"unquoted attribute {name} in {raw[:60]}")
        if tag == "img":
            self.images.append(dict(attrs))
        if tag == "figcaption":
            self._cap = []
        if tag not in VOID:
            self.stack.append(tag)

    def handle_startendtag(self, tag, attrs):
        self.handle_starttag(tag, attrs)
        if tag not in VOID:
            self.stack.pop()

    def handle_endtag(self, tag):
        if tag in VOID:
            self.errors.append(f"end tag for void element {tag}")
        elif not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes {self.stack[-1] if self.stack else 'nothing'}")
        else:
            self.stack.pop()
        if tag == "figcaption" and self._cap is not None:
            self.captions.append("".join(self._cap))
            self._cap = None

    def handle_data(self, data):
        if self._cap is not None:
            self._cap.append(data)


def parse(text):
    p = StrictHTML()
    p.feed(text)
    p.close()
    if p.stack:
        p.errors.append(f"unclosed {p.stack}")
    return p


def test_the_strict_parser_catches_broken_html():
    assert parse("<!DOCTYPE html><html><body><p>x</p></body></html>").errors == []
    assert parse("<html><body><p>x</body></html>").errors          # <p> not closed
    assert parse("<html><body><img src=x></body></html>").errors   # unquoted attribute
    assert parse("<html><body></p></body></html>").errors          # stray end tag


def _fake_cached_run(out, rmse):
    """The cached run `reproduce --quick` uses (Wo = 2, gamma = 1, preset fast), with given RMSEs."""
    d = RunCache(out / "runs", preset="fast").run_dir(2.0, 1.0)
    d.mkdir(parents=True, exist_ok=True)
    Z = np.linspace(0.0, 1.0, 21)             # Fig. 11 draws this run's <P>/beta on its theory curve
    s = {"Z": Z.tolist(), "P1_sim": (0.4 * np.sin(np.pi * Z)).tolist(), "rmse": rmse, "steps": 150,
         "wall_time_s": 21.5, "warnings": [],
         "case": {"dimensionless": {"Wo": 2.0, "gamma": 1.0, "beta": 0.0034}},
         "numerics": {"mesh": "structured", "scheme": "bdf2", "newton": "reuse-lu"},
         "mesh": {"cells": 10240}}
    (d / "summary.json").write_text(json.dumps(s))
    np.savez(d / "series.npz", P=np.zeros((2, 2)))
    return d


GOOD = {"rmse_P": 0.0080, "rmse_UY0": 0.085, "rmse_UY0_interior": 0.009, "rmse_UZ0": 0.118,
        "rmse_UZ0_interior": 0.006, "rmse_P1": 0.0137, "rmse_UY1": 0.10, "rmse_UY1_interior": 0.02,
        "rmse_UZ1": 0.14, "rmse_UZ1_interior": 0.03}


def _reproduce(out, *extra):
    code = ("import sys; from alefsi.cli import main; rc = main(sys.argv[1:]); "
            "assert 'dolfin' not in sys.modules; sys.exit(rc)")
    return subprocess.run([sys.executable, "-c", code, "reproduce", "--quick", "--out", str(out),
                           *extra], capture_output=True, text=True)


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro")
    _fake_cached_run(out, GOOD)
    r = _reproduce(out, "--check")
    return out, r


def test_report_is_valid_self_contained_html_with_every_figure(quick):
    out, r = quick
    assert r.returncode == 0, r.stderr
    text = (out / "report.html").read_text()
    p = parse(text)
    assert p.errors == [] and p.doctype
    assert not re.search(r'(src|href)="(https?:|//)', text)                # nothing external
    pngs = sorted(out.glob("fig*.png"))
    # --quick: the theory figures, and Fig. 11 for its one simulation (theory curve + symbols)
    assert [f.name for f in pngs] == ["fig02.png", "fig03.png", "fig11.png", "fig13.png"]
    with open(out / "fig11.csv") as fh:
        series = {row["series"] for row in csv.DictReader(fh)}
    assert "<P>/beta simulation Wo=2 gamma=1" in series and "<P1> theory Wo=2 gamma=1" in series
    embedded = [base64.b64decode(i["src"].split(",", 1)[1]) for i in p.images
                if i.get("src", "").startswith("data:image/png;base64,")]
    assert len(embedded) == len(pngs) == len(p.images)
    assert {b for b in embedded} == {f.read_bytes() for f in pngs}         # the very files
    # each with the paper's caption (text of runs/figNN.toml, LaTeX converted)
    assert any("The reduced complex “wavenumber” κ(Wo,γ,θ,ϑ)" in c for c in p.captions)
    assert any("The streaming pressure profile from Eq. (P1_avg) for γ=0.75" in c for c in p.captions)
    assert any("three different values of the tension coefficient" in c for c in p.captions)
    # the RMSE table, the run and its metadata
    plain = html.unescape(text)
    assert "paper's restriction unknown" in plain and "interior 0.15 <= Z <= 0.85" in plain
    assert "Wo2_gamma1" in plain and "10240 cells" in plain and "21.5 s" in plain
    assert "git commit" in plain and "dolfin" in plain


def test_table_says_which_restriction_and_that_the_papers_is_unknown(quick):
    _, r = quick
    rows = [ln for ln in r.stdout.splitlines() if ln.startswith("| Wo2_gamma1 |")]
    assert len(rows) == len(GOOD)
    assert all("paper's restriction unknown" in ln for ln in rows)
    whole = [ln for ln in rows if "U_Y at T = 0" in ln and "whole channel" in ln]
    assert len(whole) == 1 and whole[0].rstrip().endswith("| - | not checked |")   # no FAIL wall
    inner = [ln for ln in rows if "U_Y at T = 0" in ln and "interior" in ln]
    assert inner[0].rstrip().endswith("| 0.02 | yes |")
    assert "FAIL" not in r.stdout


def test_check_fails_exactly_when_a_justified_bound_is_exceeded(tmp_path):
    _fake_cached_run(tmp_path, dict(GOOD, rmse_P=0.03))                # fast's bound is 0.015
    r = _reproduce(tmp_path, "--check")
    assert r.returncode == 1
    assert "rmse_P = 0.0300 > 0.015" in r.stderr and r.stderr.count("\n") == 1
    r = _reproduce(tmp_path)                                            # without --check: a table
    assert r.returncode == 0 and "| 0.0300 |" in r.stdout and "| NO |" in r.stdout
    _fake_cached_run(tmp_path, dict(GOOD, rmse_UY0=0.5))               # whole channel: not checked
    assert _reproduce(tmp_path, "--check").returncode == 0
    r = _reproduce(tmp_path, "--check", "--preset", "coarse")           # no measured bounds: refused
    assert r.returncode == 2 and "no justified bounds for preset coarse" in r.stderr


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
needs_browser = pytest.mark.skipif(CHROMIUM is None, reason="no chromium on this machine "
                                   "(scripts/setup.sh installs it for make test)")


def _chromium(*args, timeout=120):
    r = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                        *args], capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout


@needs_browser
def test_a_browser_decodes_every_figure_at_its_size(quick, tmp_path):
    out, _ = quick
    text = (out / "report.html").read_text()
    # a copy that, once loaded, writes each image's decoded size into the title (the report itself
    # has no script); a broken data URI would decode to 0 x 0
    probe = ('<script>window.addEventListener("load", () => { document.title = "IMAGES " + '
             'JSON.stringify(Array.from(document.images, i => [i.naturalWidth, i.naturalHeight])); '
             '});</script>')
    page = tmp_path / "probe.html"
    page.write_text(text.replace("</body>", probe + "</body>"))
    dom = _chromium("--dump-dom", page.as_uri())
    m = re.search(r"<title>IMAGES (\[.*?\])</title>", dom)
    assert m, dom[:500]
    seen = json.loads(m.group(1))
    want = []
    for f in sorted(out.glob("fig*.png")):
        head = f.read_bytes()[:24]                              # PNG: IHDR width, height at 16..24
        want.append(list(struct.unpack(">II", head[16:24])))
    assert len(want) == 4 and seen == want          # figures 2, 3, 11 (one case) and 13


@needs_browser
def test_a_screenshot_of_the_report_shows_text_and_figures(quick, tmp_path):
    import matplotlib.image as mpimg
    out, _ = quick
    shot = tmp_path / "shot.png"
    _chromium("--window-size=1200,6000", f"--screenshot={shot}", (out / "report.html").as_uri())
    img = mpimg.imread(shot)[..., :3]
    assert img.shape[:2] == (6000, 1200)
    ink = img.min(axis=2) < 0.5                                  # dark pixels: text, lines
    colour = (img.max(axis=2) - img.min(axis=2)) > 0.35          # saturated: the figures' curves
    assert 0.005 < ink.mean() < 0.5
    assert ink[:300].mean() > 0.005                             # the title at the top
    assert colour.sum() > 2000                                   # the figures are painted
