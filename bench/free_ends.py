"""An experiment for the model decision of issue 26 (not a model of the package): harmonic balance
with the elastic layer's end faces traction-free instead of clamped, at (gamma, Wo) = (1, 2).

    python bench/free_ends.py [--betas 0.001,0.01,0.03] [--grade-z 0.8] [--max-time 900]

The paper's model clamps the layer at z = 0 and z = l (u = 0 there): in the suction phase the wall
next to the clamp turns steeply down and the fluid's corner, between it and the fixed inlet plane,
shuts near beta 0.35 (bench/corner.py).  Here
the end faces are free (no condition: zero traction), the top stays bonded, and the fluid mesh's
inlet and outlet lines stay fixed except at the corner they share with the interface (which moves
with the solid).  Everything else is the `fast` preset's (graded ends).  It prints a table, per beta
and for both ends (clamped: the paper's, for comparison): converged or not, wall time, the opening of
the fluid's corner (alefsi.fem.health.corner_opening: 1 at rest, 0 when the interface point 0.1 h0
from the end plane reaches it), the axial displacement of the interface's corner vertex itself, min
det F, and the largest |u_y| over the mesh.  Harmonic balance only.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def free_ends_channel(case, num):
    """A ChannelProblem whose solid end faces carry no condition (module docstring)."""
    import dolfin

    from alefsi.fem.channel import ChannelProblem
    from alefsi.fem.mesh import Ids

    class FreeEnds(ChannelProblem):
        def conditions(self, layout, p_in, us_target=None):
            bcs = super().conditions(layout, p_in, us_target)
            zero2 = dolfin.Constant((0.0, 0.0))
            bcs.walls = [dolfin.DirichletBC(layout.v, zero2, self.cm.facets, i)
                         for i in (Ids.BOTTOM, Ids.SOLID_TOP)]
            if us_target is None:
                bcs.mesh_clamped = self._clamped(layout.uhat)
            return bcs

        def _clamped(self, U):
            return (dolfin.DirichletBC(U, dolfin.Constant((0.0, 0.0)), self.cm.facets, Ids.SOLID_TOP),)

        def _mesh_fixed(self, U):
            if self.num.mesh_bc != "fixed":
                raise SystemExit("free_ends.py: only mesh_bc = fixed (the fast preset's)")
            ends = dolfin.CompiledSubDomain(
                "on_boundary && (near(x[0], 0.0, tol) || near(x[0], l, tol)) && x[1] < h0 - tol",
                l=self.case.length, h0=self.case.h0, tol=self.tol)
            zero2 = dolfin.Constant((0.0, 0.0))
            return [dolfin.DirichletBC(U, zero2, self.cm.facets, Ids.BOTTOM),
                    dolfin.DirichletBC(U, zero2, ends)]

    return FreeEnds(case, num)


def solve(beta: float, grade_z: float, max_time: float, clamped: bool, say) -> dict:
    from alefsi.case import Case, preset
    from alefsi.fem.monolithic import MonolithicProblem
    from alefsi.harmonic.balance import HarmonicBalanceError, solve_periodic
    case = Case.from_dimensionless(2.0, 1.0, beta=beta)
    num = preset("fast", grade_z=grade_z, hb_max_time=max_time)
    pb = MonolithicProblem(case, num, channel=None if clamped else free_ends_channel(case, num))
    t0 = time.perf_counter()
    row = {"ends": "clamped" if clamped else "free", "beta": beta}
    try:
        st, _ = solve_periodic(case, num, problem=pb, progress=say, **num.hb_options())
        W, row["converged"], row["reached"] = st.W, True, beta
    except HarmonicBalanceError as exc:
        W, row["converged"] = (exc.state.W if exc.state is not None else None), False
        row["reached"] = None if exc.state is None else beta * exc.state.p_amp / case.p0
        row["error"] = exc.reason[:200]
    row["wall_s"] = round(time.perf_counter() - t0, 1)
    if W is not None:
        row["opening"], row["end"] = min(pb.corner_opening(w) for w in W)
        y = pb.cm.mesh.coordinates()
        corner = int(np.argmin(np.hypot(y[:, 0], y[:, 1] - case.h0)))
        dz = np.asarray(pb.layout.uhat.sub(0).dofmap().entity_dofs(pb.cm.mesh, 0))[corner]
        row["corner_uz"] = float(min(w[dz] for w in W) / case.h0)
        row["min_det_F"] = min(pb.min_det_F(w) for w in W)
        uy = [w[np.asarray(pb.layout.uhat.sub(1).dofmap().dofs())] for w in W]
        row["max_deflection_h0"] = float(max(np.max(np.abs(u)) for u in uy) / case.h0)
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--betas", default="0.001,0.01,0.03")
    ap.add_argument("--grade-z", type=float, default=0.8)
    ap.add_argument("--max-time", type=float, default=900.0)
    a = ap.parse_args(argv)
    say = lambda line: None                                          # noqa: E731
    print("| ends | beta | converged | wall s | corner opening | corner vertex u_z / h0 | min det F | "
          "max abs(u_y) / h0 | why not |")
    print("|---|---|---|---|---|---|---|---|---|")
    for beta in (float(b) for b in a.betas.split(",")):
        for clamped in (True, False):
            r = solve(beta, a.grade_z, a.max_time, clamped, say)
            g = lambda k, f="{:.4g}": f.format(r[k]) if k in r else "-"        # noqa: E731
            print(f"| {r['ends']} | {beta:g} | {'yes' if r['converged'] else 'no'} | {r['wall_s']:.0f} | "
                  f"{g('opening')} | {g('corner_uz')} | {g('min_det_F')} | {g('max_deflection_h0')} | "
                  f"{r.get('error', '')[:90]} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
