"""Experiments for the model decision of issue 26 (not models of the package): harmonic balance at
(gamma, Wo) = (1, 2) with other ends of the elastic layer than the paper's clamp.

    python bench/ends.py free [--betas 0.001,0.01,0.03] [--grade-z 0.8] [--max-time 900]
    python bench/ends.py rigid-entry [--betas 0.25,0.5] [--length 1.0] [--grade-z 0.8]
                                     [--max-time 600] [--max-continuation 12]

The paper's model clamps the layer at z = 0 and z = l (u = 0 there), where the fluid's fixed inlet
and outlet planes meet the interface: in the suction phase the wall next to the clamp turns steeply
down and the fluid's corner, between it and the inlet plane, shuts near beta 0.35 (bench/corner.py).
Everything but the ends is the `fast` preset's (graded ends, `--grade-z`).

free         the end faces carry no condition (zero traction), the top stays bonded, and the fluid
             mesh's inlet and outlet lines stay fixed except at the corner they share with the
             interface (which moves with the solid).  Per beta, for both ends (clamped: the paper's,
             for comparison): converged or not, wall time, the fluid's corner opening
             (alefsi.fem.health: 1 at rest, 0 when the interface point 0.1 h0 from the end plane
             reaches it), the axial displacement of the interface's corner vertex itself, min det
             F, and the largest |u_y| over the mesh.
rigid-entry  the layer held rigid (u = 0, v = 0 at every solid vertex, the interface's included)
             over the first and last `--length` h0, so the soft wall begins and ends inside the
             channel, away from the inlet and outlet planes (the soft length is l - 2 x length: the
             answers are not the paper's case).  Per beta: converged or not (and the beta the
             continuation reached), wall seconds, at the soft wall's upstream end z_r the axial
             distance from z_r of the interface point 0.1 h0 downstream of it over its distance at
             rest, min det F, and the largest |u_y|/h0 on the interface.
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
                raise SystemExit("ends.py: only mesh_bc = fixed (the fast preset's)")
            ends = dolfin.CompiledSubDomain(
                "on_boundary && (near(x[0], 0.0, tol) || near(x[0], l, tol)) && x[1] < h0 - tol",
                l=self.case.length, h0=self.case.h0, tol=self.tol)
            zero2 = dolfin.Constant((0.0, 0.0))
            return [dolfin.DirichletBC(U, zero2, self.cm.facets, Ids.BOTTOM),
                    dolfin.DirichletBC(U, zero2, ends)]

    return FreeEnds(case, num)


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


def solve(beta: float, num, channel, say) -> tuple:
    """(row, problem, W): harmonic balance at (1, 2) and `beta` on `channel(case, num)` (None: the
    paper's ends); W the converged phases, or the continuation's last converged ones, or None."""
    from alefsi.case import Case
    from alefsi.fem.monolithic import MonolithicProblem
    from alefsi.harmonic.balance import HarmonicBalanceError, solve_periodic
    case = Case.from_dimensionless(2.0, 1.0, beta=beta)
    pb = MonolithicProblem(case, num, channel=None if channel is None else channel(case, num))
    row = {"beta": beta}
    t0 = time.perf_counter()
    try:
        st, _ = solve_periodic(case, num, problem=pb, progress=say, **num.hb_options())
        W, row["converged"], row["reached"] = st.W, True, beta
    except HarmonicBalanceError as exc:
        W, row["converged"] = (exc.state.W if exc.state is not None else None), False
        row["reached"] = None if exc.state is None else beta * exc.state.p_amp / case.p0
        row["error"] = exc.reason
    row["wall_s"] = time.perf_counter() - t0
    if W is not None:
        row["min_det_F"] = float(min(pb.min_det_F(w) for w in W))
    return row, pb, W


def interface(pb) -> tuple:
    """(z, u_z dofs, u_y dofs) of the interface vertices, in z order."""
    mesh, h0 = pb.cm.mesh, pb.case.h0
    y = mesh.coordinates()
    on = np.where(np.abs(y[:, 1] - h0) < 1e-8 * h0)[0]
    on = on[np.argsort(y[on, 0])]
    dz, dy = (np.asarray(pb.layout.uhat.sub(c).dofmap().entity_dofs(mesh, 0))[on] for c in (0, 1))
    return y[on, 0], dz, dy


def free(a, say):
    """The rows of `ends.py free` (a generator: each printed as it is done)."""
    from alefsi.case import preset
    num = preset("fast", grade_z=a.grade_z, hb_max_time=a.max_time)
    for beta in a.betas:
        for clamped in (True, False):
            r, pb, W = solve(beta, num, None if clamped else free_ends_channel, say)
            r["ends"] = "clamped" if clamped else "free"
            if W is not None:
                h0 = pb.case.h0
                r["opening"] = min(pb.corner_opening(w) for w in W)[0]
                _, dz, _ = interface(pb)
                r["corner_uz"] = float(min(w[dz[0]] for w in W) / h0)
                uy = np.asarray(pb.layout.uhat.sub(1).dofmap().dofs())
                r["max_deflection_h0"] = float(max(np.max(np.abs(w[uy])) for w in W) / h0)
            yield r


def rigid_entry(a, say):
    """The rows of `ends.py rigid-entry` (a generator)."""
    from alefsi.case import preset
    num = preset("fast", grade_z=a.grade_z, hb_max_time=a.max_time,
                 hb_max_continuation=a.max_continuation)
    for beta in a.betas:
        r, pb, W = solve(beta, num, lambda case, n: rigid_entry_channel(case, n, a.length), say)
        if W is not None:
            z0, dz, dy = interface(pb)
            h0 = pb.case.h0
            zr, s = a.length * h0, 0.1 * h0
            r["opening_at_zr"] = float(min((s + np.interp(zr + s, z0, w[dz])) / s for w in W))
            r["max_deflection_h0"] = float(max(np.max(np.abs(w[dy])) for w in W) / h0)
        yield r


# per experiment: its columns; CELLS: each column's row key (4 significant digits) or formatter
TABLES = {
    "free": ["ends", "beta", "converged", "wall s", "corner opening", "corner vertex u_z / h0",
             "min det F", "max abs(u_y) / h0", "why not"],
    "rigid-entry": ["beta", "converged", "beta reached", "wall s", "opening at z_r", "min det F",
                    "max abs(u_y) / h0", "why not"],
}
CELLS = {"ends": lambda r: r["ends"], "beta": lambda r: f"{r['beta']:g}",
         "converged": lambda r: "yes" if r["converged"] else "no", "wall s": lambda r: f"{r['wall_s']:.0f}",
         "beta reached": "reached", "corner opening": "opening", "corner vertex u_z / h0": "corner_uz",
         "opening at z_r": "opening_at_zr", "min det F": "min_det_F",
         "max abs(u_y) / h0": "max_deflection_h0"}


def cell(r, title, why: int) -> str:
    if title == "why not":
        return r.get("error", "")[:why]
    f = CELLS[title]
    if callable(f):
        return f(r)
    return f"{r[f]:.4g}" if r.get(f) is not None else "-"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="what", required=True)
    fr = sub.add_parser("free", help="traction-free end faces (and the clamped ones beside them)")
    fr.add_argument("--betas", default="0.001,0.01,0.03")
    fr.add_argument("--max-time", type=float, default=900.0)
    ri = sub.add_parser("rigid-entry", help="a rigid entry and exit section of the wall")
    ri.add_argument("--betas", default="0.25,0.5")
    ri.add_argument("--length", type=float, default=1.0, help="rigid section at each end, in h0")
    ri.add_argument("--max-time", type=float, default=600.0)
    ri.add_argument("--max-continuation", type=int, default=12, help="hb_max_continuation")
    for p in (fr, ri):
        p.add_argument("--grade-z", type=float, default=0.8)
    a = ap.parse_args(argv)
    a.betas = [float(b) for b in a.betas.split(",")]
    if a.what == "free":
        rows, why = free(a, lambda line: None), 90
    else:
        rows, why = rigid_entry(a, lambda line: print(line, file=sys.stderr, flush=True)), 120
        print(f"rigid entry and exit sections of {a.length:g} h0; (gamma, Wo) = (1, 2), fast preset, "
              f"grade_z {a.grade_z:g}, budget {a.max_time:g} s and {a.max_continuation} continuation "
              f"steps per beta\n")
    cols = TABLES[a.what]
    print("| " + " | ".join(cols) + " |")
    print("|" + "---|" * len(cols))
    for r in rows:
        print("| " + " | ".join(cell(r, c, why) for c in cols) + " |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
