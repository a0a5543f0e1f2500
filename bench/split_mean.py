"""The perturbation FEM's mean <P>/beta split by residual piece (issue 21 item 2, docs/validity.md).

    python bench/split_mean.py [backflow|nobackflow] [nz ny_fluid] [traction|do-nothing]

prints the device's <P>/beta at a few stations for each piece (they add up to the total: the mean
problem is linear in its forcing) and the theory's; writes bench/results/split_mean_<tag>.json.
The pieces are alefsi.fem.forms.fluid_residual's with split=True (alefsi.fem.monolithic.
MonolithicProblem(parts="pieces")): the Galerkin part and the SUPG/PSPG part split further:
  gal_inertia   rho dv/dt . w det                 (quadratic part: rho dvdt.w div uhat)
  gal_advection rho (grad_x v (v - vhat)) . w det (quadratic part: rho (grad v)(v - vhat) . w)
  gal_viscous   2 mu sym(grad_x v) : grad_x w det
  gal_pressure  -p I : grad_x w det
  gal_contin    q div_x v det
  supg          tau_M r_M . (grad_x w (v - vhat))
  pspg          tau_M r_M . grad_x q / rho
  lsic, backflow, inlet_traction as in forms.py
The mean problem is linear in its forcing, so the parts add up to <w2>.
"""
from __future__ import annotations

import numpy as np

from alefsi.case import Case, preset
from theory.params import PhysicalCase

DEVICE = dict(h0=60e-6, b0=120e-6, l=3e-3, E=1.2e6, nu=0.45, rho_f=1000.0, mu_f=1e-3, omega=314.159,
              p0=2000.0)


def device_case(**over) -> Case:
    kw = dict(DEVICE, **over)
    return Case.from_physical(PhysicalCase(**kw), label="issue-21 device")


class Split:
    """A solved perturbation problem plus the per-piece mean parts."""

    def __init__(self, case, num):
        from alefsi.fem.monolithic import MonolithicProblem
        from alefsi.perturbation.solver import PerturbationSolver
        self.case, self.num = case, num
        self.pb = MonolithicProblem(case, num, parts="pieces")
        self.S = PerturbationSolver(self.pb)
        self.pert = self.S.solve()
        self.smp = self.pb.sampler
        self.pieces = self.pb.R_parts

    def profile(self, x):
        """(<P>/beta at the stations, <q>/beta at inlet and outlet) of a mean dof vector x."""
        c = self.case
        q_scale = c.p0 * c.h0 ** 3 / (c.length * c.mu_f)
        P = self.smp.pressure(x) / (c.p0 * c.beta)
        qi, qo = self.smp.flow_rates(x) / (q_scale * c.beta)
        return P, qi, qo

    def parts(self):
        lu = self.S.mean_lu                     # the mean operator's factors, kept by solve()
        out = {}
        for name, form in self.pieces.items():
            R2 = self.pb.mean_forcing(self.pert.w1, form)
            out[name] = lu.solve(-(self.pb.Keep @ R2))
        return out


def theory_P1(case, Z):
    import theory
    th = theory.for_case(case.groups, Z=np.asarray(Z))
    return th["P1"], th["Q1"]


def main(argv) -> int:
    import json
    import time
    from pathlib import Path
    bf = (argv[0] if argv else "nobackflow") == "backflow"
    over = dict(nz=int(argv[1]), ny_fluid=int(argv[2])) if len(argv) > 2 else {}
    end_bc = argv[3] if len(argv) > 3 else "traction"
    case = device_case()
    num = preset("fast", backflow=bf, end_bc=end_bc, **over)
    t0 = time.time()
    sp_ = Split(case, num)
    parts = sp_.parts()
    Z = sp_.smp.Z
    Pth, Qth = theory_P1(case, Z)
    Ptot, qi, qo = sp_.profile(sp_.pert.w2)
    idx = [int(round(z * (Z.size - 1))) for z in (0, 0.05, 0.1, 0.25, 0.5, 0.75, 0.9, 0.95, 1.0)]
    print(f"device backflow={bf} end_bc={end_bc} nz={num.nz} ny_fluid={num.ny_fluid} "
          f"cells={sp_.pb.cm.mesh.num_cells()} ({time.time() - t0:.1f} s)")
    print("Z             " + " ".join(f"{Z[i]:8.3f}" for i in idx) + "   <q>/beta in")
    print("theory        " + " ".join(f"{Pth[i]:8.4f}" for i in idx) + f"   {Qth:.5f}")
    print("FEM total     " + " ".join(f"{Ptot[i]:8.4f}" for i in idx) + f"   {qi:.5f} {qo:.5f}")
    res = {"Z": Z.tolist(), "theory": Pth.tolist(), "Q1_theory": Qth, "total": Ptot.tolist(),
           "q_total": [qi, qo], "parts": {}}
    s = np.zeros_like(Ptot)
    for k, x in parts.items():
        P, a, b = sp_.profile(x)
        s += P
        res["parts"][k] = {"P": P.tolist(), "q": [a, b]}
        print(f"{k:14s}" + " ".join(f"{P[i]:8.4f}" for i in idx) + f"   {a:.5f}")
    print(f"max |sum of the pieces - total| = {np.max(np.abs(s - Ptot)):.2e}")
    tag = ("bf" if bf else "nb") + (f"_{num.nz}_{num.ny_fluid}" if over else "") + f"_{end_bc}"
    out = Path(__file__).resolve().parent / "results" / f"split_mean_{tag}.json"
    out.write_text(json.dumps(res))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    import sys
    sys.exit(main(sys.argv[1:]))
