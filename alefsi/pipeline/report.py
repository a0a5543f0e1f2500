"""report.html of `alefsi reproduce`: one self-contained page a person opens in a browser.

Every figure is embedded (PNG as a data: URI) with the paper's caption (runs/figNN.toml holds it
verbatim in LaTeX; `latex_to_html` turns it into text), the RMSE table against the paper's claims
(alefsi.data.compare.claim_rows), the simulations used (case, mesh, steps, wall time, warnings), the
provenance and the timings.  No external resource (no script, no stylesheet link, no font).
Written to a temp file and renamed.  No dolfin import.
"""
from __future__ import annotations

import base64
import datetime
import html
import re
import sys
from pathlib import Path

from alefsi import figures
from alefsi.output.provenance import provenance
from alefsi.output.rundir import write_bytes_atomic

__all__ = ["write_report", "latex_to_html", "render_report"]

_SYMBOLS = {
    r"\Wor": "Wo", r"\Real": "Re", r"\Imag": "Im", r"\kappa": "κ", r"\gamma": "γ", r"\theta": "θ",
    r"\vartheta": "ϑ", r"\beta": "β", r"\pi": "π", r"\epsilon": "ε", r"\nu": "ν", r"\omega": "ω",
    r"\langle": "⟨", r"\rangle": "⟩", r"\equiv": "≡", r"\lesssim": "≲", r"\gtrsim": "≳",
    r"\approx": "≈", r"\to": "→", r"\infty": "∞", r"\times": "×", r"\cdot": "·", r"\ldots": "…",
    r"\re": "e", r"\ri": "i", r"\mathcal{T}": "𝒯",
}
_REFS = (("eqref", "({})"), ("ref", "[{}]"), ("cite", "[{}]"))


def latex_to_html(tex: str) -> str:
    """A caption's LaTeX as HTML text: symbols as Unicode, sub/superscripts as <sub>/<sup>,
    references as their labels ("Eq. [Pa0_soln]": the paper's numbers need its compiled source)."""
    s = html.escape(" ".join(tex.split()), quote=False)
    refs = []                                    # labels kept out of the sub/superscript rules

    def ref(m, f):
        refs.append(f.format(re.sub(r"^(eq|sec|fig|table):", "", m.group(1))))
        return f"\x00{len(refs) - 1}\x00"
    for cmd, fmt in _REFS:
        s = re.sub(r"\\" + cmd + r"\{([^}]*)\}", lambda m, f=fmt: ref(m, f), s)
    s = re.sub(r"\\(?:mathrm|emph|textit|textbf|text|texorpdfstring)\{([^{}]*)\}", r"\1", s)
    s = re.sub(r"\\frac\{([^{}]*)\}\{([^{}]*)\}", r"(\1)/(\2)", s)
    for k in sorted(_SYMBOLS, key=len, reverse=True):
        s = re.sub(re.escape(k) + r"(?![A-Za-z])", _SYMBOLS[k], s)
    for _ in range(3):                                   # nested sub/superscripts
        s = re.sub(r"_\{([^{}]*)\}", r"<sub>\1</sub>", s)
        s = re.sub(r"\^\{([^{}]*)\}", r"<sup>\1</sup>", s)
    s = re.sub(r"_([A-Za-z0-9])", r"<sub>\1</sub>", s)
    s = re.sub(r"\^([A-Za-z0-9])", r"<sup>\1</sup>", s)
    s = s.replace("``", "“").replace("''", "”").replace("---", "—").replace("--", "–")
    s = re.sub(r"\\[,;! ]", " ", s).replace("~", " ").replace("$", "")
    s = re.sub(r"\\([A-Za-z]+)", r"\1", s)               # any other command: its name
    s = s.replace("{", "").replace("}", "")
    return re.sub("\x00(\\d+)\x00", lambda m: refs[int(m.group(1))], s)


_CSS = """body{font-family:sans-serif;max-width:70em;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;font-size:0.85em;margin:1em 0}td,th{border:1px solid #bbb;
padding:0.2em 0.5em;text-align:left;vertical-align:top}th{background:#eee}
figure{margin:2em 0;border-top:1px solid #ccc;padding-top:1em}img{max-width:100%}
figcaption{font-size:0.9em;line-height:1.4}.no{color:#b00;font-weight:bold}.note{color:#555}"""


def _table(header, rows) -> str:
    e = lambda x: html.escape(str(x))                                   # noqa: E731
    head = "".join(f"<th>{e(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _rmse_section(rows) -> str:
    e = html.escape
    if not rows:
        return "<p>No simulation was part of this reproduction.</p>"
    cells = []
    for r in rows:
        within = "not checked" if r["within"] is None else ("yes" if r["within"] else
                                                            '<span class="no">NO</span>')
        bound = "–" if r["bound"] is None else f"{r['bound']:g}"
        cells.append([e(r["run"]), e(r["quantity"]), e(r["restriction"]), f"{r['rmse']:.4f}",
                      f"≈{r['paper']:g} ({e(r['paper_where'])}; {e(r['paper_restriction'])})", bound,
                      within])
    notes = "".join(f"<li>{e(w)}: {e(n)}</li>" for w, n in
                    dict.fromkeys((r["paper_where"], r["paper_note"]) for r in rows))
    sources = dict.fromkeys((r["key"], r["bound"], r["bound_source"]) for r in rows
                            if r["bound"] is not None)
    bounds = "".join(f"<li>{e(k)} &le; {b:g}: {e(src)}</li>" for k, b, src in sources)
    return (_table(["run", "quantity", "our restriction", "RMSE", "paper", "our bound", "within"],
                   cells)
            + "<p class=\"note\">The paper gives one “maximum root-mean-squared error ≈ x across all "
              "simulations shown” per figure and never says over which stations or phases:</p><ul>"
            + notes + "</ul><p class=\"note\">Our bounds are what correct runs of this preset "
              "measured (quantities without one are not checked):</p><ul>"
            + (bounds or "<li>none for this preset</li>") + "</ul>")


def _runs_section(summaries) -> str:
    e = html.escape
    rows = []
    for d, s in summaries:
        g = (s.get("case") or {}).get("dimensionless", {})
        num = s.get("numerics") or {}
        warn = "<br>".join(e(w) for w in s.get("warnings", [])) or "–"
        rows.append([e(Path(d).name), f"Wo={g.get('Wo', float('nan')):.4g}, "
                     f"γ={g.get('gamma', float('nan')):.4g}, β={g.get('beta', float('nan')):.4g}",
                     e(f"{num.get('mesh')} {s.get('mesh', {}).get('cells')} cells, {num.get('scheme')}, "
                       f"{num.get('newton')}"), str(s.get("steps")),
                     f"{float(s.get('wall_time_s', float('nan'))):.1f} s", warn])
    if not rows:
        return "<p>None.</p>"
    return _table(["run", "case", "numerics", "steps", "wall time", "warnings"], rows)


def _provenance_section(wall: float, args) -> str:
    e = html.escape
    p = provenance()
    git = p["git"] or {}
    items = [("alefsi", p["alefsi"]),
             ("git commit", f"{git.get('commit', 'not a git checkout')}"
                            f"{' (modified)' if git.get('dirty') else ''}"),
             ("Python", p["python"]), *[(k, v) for k, v in p["versions"].items()],
             ("host", f"{p['host']['node']}, {p['host']['platform']}, {p['host']['usable_cores']} "
                      f"usable of {p['host']['cpu_count']} cores"),
             ("command", " ".join(["alefsi", *sys.argv[1:]]) if sys.argv else "alefsi"),
             ("preset", args.preset), ("total wall time", f"{wall:.1f} s")]
    return _table(["", ""], [[e(k), e(str(v))] for k, v in items])


def _figures_section(figure_files, args=None) -> str:
    e = html.escape
    out = []
    for n, files, seconds in figure_files:
        spec = figures.load_spec(n)
        theory, solid = figures.figure_variant(spec, getattr(args, "theory", None),
                                               getattr(args, "solid", None))
        sim = f", {solid} solid" if figures.module(n).NEEDS_SIMULATION else ""
        drawn = (f'<span class="note">[drawn with the {theory} theory{sim}: '
                 f'{e(spec.get("variant", {}).get("why", ""))}]</span> ')
        png = next((f for f in files if Path(f).suffix == ".png"), None)
        if png is None:
            continue
        data = base64.b64encode(Path(png).read_bytes()).decode("ascii")
        cap = latex_to_html(spec.get("caption", spec.get("title", "")))
        out.append(f'<figure id="fig{n:02d}"><img alt="Figure {n}" src="data:image/png;base64,{data}">'
                   f"<figcaption><b>Fig. {n}</b> (the paper's caption). {cap} {drawn}"
                   f'<span class="note">[rendered in {seconds:.1f} s; files: '
                   f"{e(', '.join(Path(f).name for f in files))}]</span></figcaption></figure>")
    return "".join(out)


def _notes_section(notes) -> str:
    """What the figures' data lacks (grid cases that failed): said before anything else."""
    if not notes:
        return ""
    items = "".join(f"<li>{html.escape(n)}</li>" for n in notes)
    return ('<h2 class="no">Incomplete data</h2><p>Figures drawn from these data sets are missing '
            f"values (blank cells, missing symbols):</p><ul>{items}</ul>")


def render_report(*, args, figure_files, rows, summaries, wall, notes=()) -> str:
    when = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    mode = "quick (theory figures and one simulation)" if args.quick else "all figures"
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<title>alefsi reproduction report</title>"
            f"<style>{_CSS}</style></head><body>"
            "<h1>Reproduction of Rade, Pande &amp; Christov, elastoinertial rectification in 2D "
            "deformable channels</h1>"
            f"<p>Made by <code>alefsi reproduce</code> ({html.escape(mode)}) on {when}.</p>"
            f"{_notes_section(notes)}"
            f"<h2>RMSE: theory vs simulation, against the paper's claims</h2>{_rmse_section(rows)}"
            f"<h2>Simulations</h2>{_runs_section(summaries)}"
            f"<h2>Figures</h2>{_figures_section(figure_files, args)}"
            f"<h2>Provenance and timings</h2>{_provenance_section(wall, args)}"
            "</body></html>\n")


def write_report(path, **kw) -> Path:
    path = Path(path)
    write_bytes_atomic(path, render_report(**kw).encode("utf-8"))
    return path
