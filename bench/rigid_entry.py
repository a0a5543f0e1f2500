"""An experiment for the model decision of issue 26 (not a model of the package): harmonic balance
with a rigid entry and exit section of the wall, at (gamma, Wo) = (1, 2).

    python bench/rigid_entry.py [--betas 0.25,0.5] [--length 1.0] [--grade-z 0.8] [--max-time 600]
                                [--max-continuation 12]

In the paper's model the soft wall meets the fluid's fixed inlet plane at the clamp, and the
fluid's corner there shuts near beta 0.35 (bench/corner.py).  Here the layer is held rigid
(u = 0, v = 0 at every solid vertex, the interface's included) over the first and last `--length`
h0 of the channel, so the soft wall begins and ends inside the channel, away from the inlet and
outlet planes; everything else is the `fast` preset's (graded ends; the soft length is l - 2 x
length, so the answers are not the paper's case).  Per beta: converged or not (and the beta the
continuation reached), wall seconds, min det F over the phases, and at the soft wall's upstream
end z_r: the axial distance from z_r of the interface point 0.1 h0 downstream of it, over its
distance at rest (the clamped model's corner opening measured at z_r), and the largest |u_y|/h0.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def rigid_entry_channel(case, num, length: float):
    """A ChannelProblem with the solid held at every vertex within `length` h0 of the ends."""
    import dolfin

    from alefsi.fem.channel import ChannelProblem

    class RigidEntry(ChannelProblem):
        def _rigid(self, space):
            where = dolfin.CompiledSubDomain("x[1] > h0 - tol && (x[0] < r + tol || x[0] > l - r - tol)",
                                             h0=self.case.h0, r=length * self.case.h0,
                                             l=self.case.length, tol=self.tol)
            return dolfin.DirichletBC(space, dolfin.Constant((0.0, 0.0)), where, "pointwise")

        def conditions(self, layout, p_in, us_target=None):
            bcs = super().conditions(layout, p_in, us_target)
            bcs.walls = [*bcs.walls, self._rigid(layout.v)]
            if us_target is None:
                bcs.mesh_clamped = (*bcs.mesh_clamped, self._rigid(layout.uhat))
            return bcs

    return RigidEntry(case, num)


def solve(beta: float, length: float, grade_z: float, max_time: float, say,
          max_continuation: int = 12) -> dict:
    from alefsi.case import Case, preset
    from alefsi.fem.monolithic import MonolithicProblem
    from alefsi.harmonic.balance import HarmonicBalanceError, solve_periodic
    case = Case.from_dimensionless(2.0, 1.0, beta=beta)
    num = preset("fast", grade_z=grade_z, hb_max_time=max_time, hb_max_continuation=max_continuation)
    pb = MonolithicProblem(case, num, channel=rigid_entry_channel(case, num, length))
    row = {"beta": beta}
    t0 = time.perf_counter()
    try:
        st, _ = solve_periodic(case, num, problem=pb, progress=say, **num.hb_options())
        W, row["converged"], row["reached"] = st.W, True, beta
    except HarmonicBalanceError as exc:
        W, row["converged"] = (exc.state.W if exc.state is not None else None), False
        row["reached"] = None if exc.state is None else beta * exc.state.p_amp / case.p0
        row["error"] = exc.reason[:160]
    row["wall_s"] = time.perf_counter() - t0
    if W is not None:
        mesh, h0 = pb.cm.mesh, case.h0
        y = mesh.coordinates()
        on = np.where(np.abs(y[:, 1] - h0) < 1e-8 * h0)[0]
        on = on[np.argsort(y[on, 0])]
        dz, dy = (np.asarray(pb.layout.uhat.sub(c).dofmap().entity_dofs(mesh, 0))[on] for c in (0, 1))
        z0, zr, s = y[on, 0], length * h0, 0.1 * h0
        row["opening_at_zr"] = float(min((s + np.interp(zr + s, z0, w[dz])) / s for w in W))
        row["min_det_F"] = float(min(pb.min_det_F(w) for w in W))
        row["max_deflection_h0"] = float(max(np.max(np.abs(w[dy])) for w in W) / h0)
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--betas", default="0.25,0.5")
    ap.add_argument("--length", type=float, default=1.0, help="rigid section at each end, in h0")
    ap.add_argument("--grade-z", type=float, default=0.8)
    ap.add_argument("--max-time", type=float, default=600.0)
    ap.add_argument("--max-continuation", type=int, default=12, help="hb_max_continuation")
    a = ap.parse_args(argv)
    say = lambda line: print(line, file=sys.stderr, flush=True)      # noqa: E731
    print(f"rigid entry and exit sections of {a.length:g} h0; (gamma, Wo) = (1, 2), fast preset, "
          f"grade_z {a.grade_z:g}, budget {a.max_time:g} s and {a.max_continuation} continuation steps "
          f"per beta\n")
    print("| beta | converged | beta reached | wall s | opening at z_r | min det F | max abs(u_y) / h0 "
          "| why not |")
    print("|---|---|---|---|---|---|---|---|")
    for beta in (float(b) for b in a.betas.split(",")):
        r = solve(beta, a.length, a.grade_z, a.max_time, say, a.max_continuation)
        g = lambda k: f"{r[k]:.4g}" if r.get(k) is not None else "-"          # noqa: E731
        print(f"| {beta:g} | {'yes' if r['converged'] else 'no'} | {g('reached')} | {r['wall_s']:.0f} | "
              f"{g('opening_at_zr')} | {g('min_det_F')} | {g('max_deflection_h0')} | "
              f"{r.get('error', '')[:120]} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
