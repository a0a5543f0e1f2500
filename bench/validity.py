"""The measurements behind the validity rules (docs/validity.md), by the perturbation FEM on the fast
mesh (its O(beta) answer has no time or transient error, so the difference from the theory is the
model's):

  1. the outlet backflow term: rms of its part of <P>/beta (with - without the term) against
     Wo^2/gamma, over the paper's corner and beyond -> the coefficient C of C Wo^2/gamma;
  2. slenderness: rmse(<P>/beta) and the rest at eps_f = eps_s = 0.03 .. 0.3 (Wo = gamma = 1);
  3. Poisson ratio: the same at nu = 0.45 .. 0.499;
  4. the verdict of every method's checks for the paper's 12 cases and the issue's device.

    python bench/validity.py [--out bench/results/validity.md]
"""
from __future__ import annotations

import sys
import time
from pathlib import Path


import numpy as np  # noqa: E402

from alefsi.case import Case, preset  # noqa: E402
from alefsi.perturbation.run import simulate_perturbation  # noqa: E402
from theory.params import PhysicalCase  # noqa: E402

DEVICE = PhysicalCase(h0=60e-6, b0=120e-6, l=3e-3, E=1.2e6, nu=0.45, rho_f=1000.0, mu_f=1e-3,
                      omega=314.159, p0=2000.0)
BACKFLOW_CASES = [(1, 1.5), (2, 1), (3, 1), (3, 0.5), (2, 0.25), (3, 0.25), (4, 0.25), (1, 0.1), (2, 0.1)]
PAPER = [(w, g) for g in (0.5, 0.75, 1.0, 1.5) for w in (1.0, 2.0, 3.0)]


def _run(case, **num):
    return simulate_perturbation(case, preset("fast", **num), quiet=True)


def backflow_table() -> list:
    lines = ["| Wo | gamma | Wo^2/gamma | eps_f | rms of the backflow part of <P>/beta | / (Wo^2/gamma) "
             "| max abs(<P1>) theory | rmse_P1 with / without | <Q>/beta with / without / theory |",
             "|---|---|---|---|---|---|---|---|---|"]
    for Wo, g in BACKFLOW_CASES:
        c = Case.paper(Wo, g) if g >= 0.5 else Case.from_dimensionless(Wo, g)
        a, b = _run(c), _run(c, backflow=False)
        th = a.summary["rmse"]["theory"]
        d = np.sqrt(np.mean((a.P1_sim - b.P1_sim) ** 2))
        lines.append(f"| {Wo:g} | {g:g} | {Wo ** 2 / g:.3g} | {c.groups.eps_f:.3g} | {d:.4f} | "
                     f"{d / (Wo ** 2 / g):.4f} | {np.max(np.abs(th['P1'])):.3f} | "
                     f"{a.summary['rmse']['rmse_P1']:.4f} / {b.summary['rmse']['rmse_P1']:.4f} | "
                     f"{a.summary['Q1_in_sim']:.4f} / {b.summary['Q1_in_sim']:.4f} / {th['Q1']:.4f} |")
        print(lines[-1], flush=True)
    return lines


def _row(label, r) -> str:
    m = r["rmse"]
    p1 = np.max(np.abs(m["theory"]["P1"]))
    return (f"| {label} | {m['rmse_P']:.4f} | {m['rmse_P1']:.4f} ({100 * m['rmse_P1'] / p1:.0f} % of "
            f"{p1:.3f}) | {m['rmse_UY0_interior']:.4f} | {m['rmse_UZ0_interior']:.4f} | "
            f"{r['validity']['verdict']} {','.join(r['validity']['codes'])} |")


def range_tables() -> list:
    head = ["| case | rmse_P | rmse_P1 | rmse_UY0 interior | rmse_UZ0 interior | verdict |",
            "|---|---|---|---|---|---|"]
    lines = ["Slenderness, Wo = gamma = 1, eps_f = eps_s, no backflow term:", "", *head]
    for eps in (0.03, 0.05, 0.1, 0.2, 0.3):
        s = _run(Case.from_dimensionless(1.0, 1.0, eps_f=eps, eps_s=eps), backflow=False).summary
        lines.append(_row(f"eps = {eps:g}", s))
        print(lines[-1], flush=True)
    lines += ["", "Poisson ratio, Wo = gamma = 1, the paper's eps, no backflow term:", "", *head]
    for nu in (0.45, 0.47, 0.48, 0.49, 0.495, 0.499):
        s = _run(Case.from_dimensionless(1.0, 1.0, nu=nu), backflow=False).summary
        lines.append(_row(f"nu = {nu:g}", s))
        print(lines[-1], flush=True)
    return lines


def verdicts() -> list:
    lines = ["| case | verdict (backflow on) | rules | verdict (--no-backflow) | rules |", "|---|---|---|---|---|"]
    cases = [(f"paper Wo={w:g} gamma={g:g}", Case.paper(w, g)) for w, g in PAPER]
    cases.append(("the device of issue 21", Case.from_physical(DEVICE)))
    for label, c in cases:
        a, b = _run(c).summary["validity"], _run(c, backflow=False).summary["validity"]
        lines.append(f"| {label} | {a['verdict']} | {', '.join(a['codes']) or '-'} | {b['verdict']} | "
                     f"{', '.join(b['codes']) or '-'} |")
        print(lines[-1], flush=True)
    return lines


def main(argv) -> int:
    out = Path(argv[argv.index("--out") + 1]) if "--out" in argv else Path("bench/results/validity.md")
    t0 = time.perf_counter()
    body = ["# The measurements behind the validity rules (bench/validity.py)", "",
            "Perturbation FEM, preset fast (structured 256 x (12 + 8), graded), tau_M's dt = T/50. "
            "Made by `python bench/validity.py`; docs/validity.md explains the rules.", "",
            "## 1. The outlet backflow term", "", *backflow_table(), "",
            "## 2. Slenderness and the Poisson ratio", "", *range_tables(), "",
            "## 3. Verdicts", "", *verdicts(), "", f"({time.perf_counter() - t0:.0f} s)"]
    out.write_text("\n".join(body) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
