"""Which theory does the FEM support: the paper's equations or the published script's (issue 11)?

On the paper's 12 simulated cases (gamma in {0.5, 0.75, 1, 1.5} x Wo in {1, 2, 3}, the paper's
dimensional cases), the RMSE of the FEM against both theory variants (theory.variants): the first
harmonic of the pressure P0, the streaming pressure <P>/beta, the streaming flux <Q1> (relative
difference) and the streaming displacements <U_Y>/beta, <U_Z>/beta over 0.15 <= Z <= 0.85.  FEM: the
perturbation method on the `fast` mesh (exact to the theory's order, no time error) with the
neo-Hookean solid (the paper's text) and, for the displacements, also with SVK (the published
scripts').  Writes bench/results/variants_vs_fem.md.

    .venv/bin/python bench/variants_vs_fem.py
    .venv/bin/python bench/variants_vs_fem.py --time-domain OUT/runs

The second form takes the time-domain runs instead (the `fast` runs of the 12 cases in a run cache,
e.g. the one `alefsi reproduce --all --out OUT` leaves) and writes bench/results/variants_vs_td.md:
the same table for the simulations the figures show (their time-stepping and transient error
included).
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CASES = [(g, w) for g in (0.5, 0.75, 1.0, 1.5) for w in (1.0, 2.0, 3.0)]
VARIANTS = ("paper", "published-script")
INTERIOR = (0.15, 0.85)


def rms(a):
    return float(np.sqrt(np.mean(np.abs(np.asarray(a)) ** 2)))


def errors(res, case, variant):
    import theory
    Z = res.Z
    th = theory.for_case(case.groups, Z=Z, variant=variant)
    m = (Z >= INTERIOR[0]) & (Z <= INTERIOR[1])
    return {"P0": rms(res.P0_sim - th["P0a"]), "P1": rms(res.P1_sim - th["P1"]),
            "Q1": (res.summary["Q1_in_sim"] - th["Q1"]) / th["Q1"],
            "UY1": rms((res.UY1_sim - th["UY1"])[m]), "UZ1": rms((res.UZ1_sim - th["UZ1"])[m])}


class _TimeDomainRun:
    """The arrays errors() reads, from a finished time-domain run folder (no dolfin)."""

    def __init__(self, d):
        from alefsi.output.rundir import load_run
        s = load_run(d)
        self.Z, self.P1_sim, self.UY1_sim, self.UZ1_sim = s["Z"], s["P1_sim"], s["UY1_sim"], s["UZ1_sim"]
        self.P0_sim = s["P0_sim_re"] + 1j * s["P0_sim_im"]
        self.summary = s


def time_domain(cache: Path):
    from alefsi.case import Case
    rows = []
    for g, w in CASES:
        found = sorted(cache.glob(f"Wo{w:g}_gamma{g:g}_fast_*/summary.json"))
        if len(found) != 1:
            sys.exit(f"{cache}: {len(found)} finished fast runs of Wo={w:g} gamma={g:g} (want 1)")
        res = _TimeDomainRun(found[0].parent)
        rows.append(("neohookean", g, w, {v: errors(res, Case.paper(w, g), v) for v in VARIANTS}))
    title = (f"# The FEM against the two theory variants (12 paper cases, time-domain `fast` runs of "
             f"{cache.name}/)")
    return rows, title, "variants_vs_td.md"


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "--time-domain":
        report(*time_domain(Path(sys.argv[2])))
    elif len(sys.argv) == 1:
        report(*perturbation_runs())
    else:
        sys.exit(__doc__)


def perturbation_runs():
    from alefsi.case import Case, preset
    from alefsi.perturbation.run import simulate_perturbation
    from alefsi.fem.monolithic import MonolithicProblem
    rows = []
    for law in ("neohookean", "svk"):
        num = preset("fast", solid=law)
        pb = None
        for g, w in CASES:
            case = Case.paper(w, g)
            if pb is None or not pb.same_mesh(case):
                pb = MonolithicProblem(case, num)
            res = simulate_perturbation(case, num, quiet=True, compare=False, problem=pb)
            rows.append((law, g, w, {v: errors(res, case, v) for v in VARIANTS}))
            print(law, g, w, {v: {k: round(x, 4) for k, x in rows[-1][3][v].items()} for v in VARIANTS},
                  flush=True)
    return rows, ("# The FEM against the two theory variants (12 paper cases, perturbation FEM, "
                  "`fast` mesh)"), "variants_vs_fem.md"


def report(rows, title, name):
    laws = list(dict.fromkeys(r[0] for r in rows))
    lines = [title, "",
             "paper = the paper's equations (kappa and U_Y with the vartheta f1 term); published-script = "
             "FinalPlotting.m's (no vartheta term; docs/theory-variants.md).  RMSE over the 201 stations "
             "(P0: complex first harmonic of P/p0; P1: <P>/beta), displacements over 0.15 <= Z <= 0.85; "
             "dQ1: (FEM - theory)/theory of the rectified flux.", "",
             "| solid | gamma | Wo | P0 paper | P0 script | P1 paper | P1 script | dQ1 paper | dQ1 script "
             "| <U_Y> paper | <U_Y> script | <U_Z> paper | <U_Z> script |", "|" + "---|" * 13]
    for law, g, w, e in rows:
        p, s = e["paper"], e["published-script"]
        lines.append(f"| {law} | {g:g} | {w:g} | {p['P0']:.4f} | {s['P0']:.4f} | {p['P1']:.4f} | {s['P1']:.4f} "
                     f"| {p['Q1']:+.3f} | {s['Q1']:+.3f} | {p['UY1']:.3f} | {s['UY1']:.3f} | {p['UZ1']:.3f} "
                     f"| {s['UZ1']:.3f} |")
    lines += ["", "Mean over the 12 cases:", "", "| solid | variant | P0 | P1 | abs dQ1 | <U_Y> | <U_Z> |",
              "|---|---|---|---|---|---|---|"]
    for law in laws:
        for v in VARIANTS:
            es = [e[v] for l_, _, _, e in rows if l_ == law]
            lines.append(f"| {law} | {v} | " + " | ".join(
                f"{np.mean([abs(x[k]) for x in es]):.4f}" for k in ("P0", "P1", "Q1", "UY1", "UZ1")) + " |")
    text = "\n".join(lines) + "\n"
    (ROOT / "bench" / "results" / name).write_text(text)
    print(text)


if __name__ == "__main__":
    main()
