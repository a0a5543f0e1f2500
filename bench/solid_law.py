"""Why the solid law decides the streaming displacements (issue 11), with the perturbation FEM.

For neo-Hookean (the paper's text) and Saint Venant-Kirchhoff (the published scripts) on the `fast`
mesh, (gamma, Wo) = (1, 2): the O(beta) mean displacements <U_Y>/beta, <U_Z>/beta at the interface,
split by the block of the residual whose quadratic part drives them (fluid / solid law / mesh
law), against the theory (whose foundation model is linear in the solid).  Also the same split
with nu = 0.3 (lambda/G = 1.5 instead of 9), where SVK's extra second-order stress should shrink.
Prints a markdown table; writes bench/results/solid_law.md.

    .venv/bin/python bench/solid_law.py
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

INTERIOR = (0.15, 0.85)


def parts(case, law):
    from alefsi.case import preset
    from alefsi.fem.monolithic import MonolithicProblem
    from alefsi.perturbation.solver import PerturbationSolver
    num = preset("fast", solid=law)
    pb = MonolithicProblem(case, num)
    s = PerturbationSolver(pb)
    pert = s.solve()
    split = s.mean_parts(pert.w1)
    smp = pb.sampler
    scale = case.beta ** 2 * case.h0                 # <u>/(beta^2 h0) = <U>/beta
    out = {}
    for name, x in [("total", pert.w2), *split.items()]:
        uy, uz = smp.interface(x)
        out[name] = (uy / scale, uz / scale)
    return smp.Z, out


def rms(a, mask=None):
    a = np.asarray(a)
    return float(np.sqrt(np.mean((a if mask is None else a[mask]) ** 2)))


def main():
    import theory
    from alefsi.case import Case
    lines = ["# Streaming displacements and the solid law (perturbation FEM, `fast` mesh)", "",
             "(gamma, Wo) = (1, 2).  <U>/beta at the interface.  The mean problem is linear in its "
             "forcing, so <w2> = fluid part + solid part + mesh part, each driven by the quadratic part "
             "of that block of the residual (the mesh part is zero at the interface).  theory: "
             "eq:combined_foundation_avg, a LINEAR foundation driven by the fluid's mean traction.  "
             "RMS over the 201 stations (whole) / over 0.15 <= Z <= 0.85 (int.); values at Z = 0.05.",
             "",
             "| nu | law | total - theory UY whole / int. | total - theory UZ whole / int. "
             "| fluid part - theory UY / UZ int. | solid part UY / UZ int. | UY, UZ at Z = 0.05 (theory) |",
             "|" + "---|" * 7]
    for nu in (0.45, 0.3):
        case = Case.paper(2.0, 1.0) if nu == 0.45 else Case.from_dimensionless(2.0, 1.0, nu=nu)
        for law in ("neohookean", "svk"):
            Z, out = parts(case, law)
            th = theory.for_case(case.groups, Z=Z)
            m = (Z >= INTERIOR[0]) & (Z <= INTERIOR[1])
            i = int(np.argmin(np.abs(Z - 0.05)))
            (ty, tz), (fy, fz), (sy, sz) = out["total"], out["fluid"], out["solid"]
            dy, dz = ty - th["UY1"], tz - th["UZ1"]
            lines.append(f"| {nu:g} | {law} | {rms(dy):.3f} / {rms(dy, m):.3f} | {rms(dz):.3f} / {rms(dz, m):.3f} "
                         f"| {rms(fy - th['UY1'], m):.3f} / {rms(fz - th['UZ1'], m):.3f} "
                         f"| {rms(sy, m):.3f} / {rms(sz, m):.3f} | {ty[i]:+.2f}, {tz[i]:+.2f} "
                         f"({th['UY1'][i]:+.2f}, {th['UZ1'][i]:+.2f}) |")
            print(lines[-1], flush=True)
    text = "\n".join(lines) + "\n"
    (ROOT / "bench" / "results" / "solid_law.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
