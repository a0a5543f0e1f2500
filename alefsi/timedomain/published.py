"""The published data set's per-step files, written by our runs (`--write-published-layout`).

The published scripts write, for each step of the last cycle, into a folder named after the case
(`FSIGm1pt0Wo2` for gamma = 1, Wo = 2), with np.savetxt ('%.18e', comma-separated, no header), in SI
units, on the REFERENCE mesh, file suffix = the loop counter c = n - 1 (the state at t = (c+1) Dt):

    pmean%06d.csv     500 x 1  the plain mean of p at y = linspace(0, h0, 500) for each of the
                               stations z = linspace(0, l, 500)                                 [Pa]
    dispdata%06d.csv  500 x 2  (u_z, u_y) of the mesh displacement at (z_j, h0)                   [m]
    qin%06d.csv       1 x 4    int v.n_y and int v.n_x dGamma_x/dGamma_y (Nanson) over the inlet,
                               then the same over the outlet (inlet values < 0 for flow in +z)  [m^2/s]
    vDataIn/Mid/Out%06d.csv  351 x 2  (v_z, v_y) at y = linspace(0, h0, 351), z = 0, l/2, l       [m/s]

We fill them the same way (point values through precomputed sparse operators, alefsi.fem.sampling), so
`alefsi compare` and the published plotting script read our faithful runs like the published data.
Which steps: those with n >= N - steps_per_cycle (the published 2100..2450 of 2450: one cycle with
both ends), or, for a run that may stop early (stop_tol), a rolling window of that many files.
A case given only by its groups has no SI units: the paper's units stand in (alefsi_layout.json says so).
"""
from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from alefsi.data.archive import PROFILE_STATIONS, PUBLISHED_FILES
from alefsi.fem.forms import Kinematics, Measures
from alefsi.fem.sampling import point_operator
from alefsi.output.rundir import write_bytes_atomic, write_json_atomic

__all__ = ["folder_name", "PublishedFiles", "N_STATIONS", "N_PROFILE"]

N_STATIONS = 500          # pmean stations along z, points per height average, interface points
N_PROFILE = 351           # points of each velocity profile
FORMAT = "%.18e"          # np.savetxt's default, as the published scripts


def _number(x: float) -> str:
    """1 -> '1pt0', 0.5 -> '0pt5', 0.75 -> '0pt75' (the published folder names: FSIGm0pt5Wo1);
    rounded to 3 decimals (the paper's dimensional cases give gamma = 0.999992 for 1)."""
    s = f"{round(x, 3):g}"
    return s.replace(".", "pt") if "." in s else f"{s}pt0"


def folder_name(case) -> str:
    g = case.groups
    return f"FSIGm{_number(g.gamma)}Wo{round(g.Wo, 3):g}"


class PublishedFiles:
    """Operators and writer of the published files for one solver (collective under MPI)."""

    def __init__(self, solver, run_dir, root: bool = True):
        import dolfin
        self.solver, self.root = solver, root
        self.case = case = solver.case
        cm, W, Vm = solver.cm, solver.W, solver.Vm
        self.dir = Path(run_dir) / folder_name(case) if run_dir is not None else None
        l, h0 = case.length, case.h0
        wc = len(W.dofmap().tabulate_local_to_global_dofs())
        mc = len(Vm.dofmap().tabulate_local_to_global_dofs())
        z = np.linspace(0.0, l, N_STATIONS)
        y = np.linspace(0.0, h0, N_STATIONS)
        pts = np.column_stack([np.repeat(z, N_STATIONS), np.tile(y, N_STATIONS)])
        avg = sp.kron(sp.identity(N_STATIONS), np.full((1, N_STATIONS), 1.0 / N_STATIONS))
        self.pmean = (avg @ point_operator(W.sub(1), wc, pts)).tocsr()
        ipts = np.column_stack([z, np.full_like(z, h0)])
        self.disp = [point_operator(Vm.sub(j), mc, ipts) for j in (0, 1)]
        yp = np.linspace(0.0, h0, N_PROFILE)
        self.prof = {}
        for kind, (_, Zs) in PROFILE_STATIONS.items():          # vDataIn/Mid/Out at Z = 0, 1/2, 1
            ppts = np.column_stack([np.full_like(yp, Zs * l), yp])
            self.prof[kind] = [point_operator(W.sub(0).sub(j), wc, ppts) for j in (0, 1)]
        dm = Measures.of(cm)
        v = dolfin.split(solver.vp)[0]
        nanson = Kinematics(solver.uhat).nanson(dm.n_y)
        self.qforms = [dolfin.Form(dolfin.dot(v, n) * ds, form_compiler_parameters=solver.fcp)
                       for ds in (dm.ds_in, dm.ds_out) for n in (dm.n_y, nanson)]
        self.u = case.si_units
        self.written = []

    def _sample(self) -> dict:
        s, par = self.solver, self.solver.par
        x, m = par.local_values(s.vp), par.local_values(s.uhat)
        u = self.u
        out = {"pmean": par.sum(self.pmean @ x)[:, None] * u.stress,
               "dispdata": np.column_stack([par.sum(M @ m) for M in self.disp]) * u.length,
               "qin": np.array([[_assemble(f) for f in self.qforms]]) * u.velocity * u.length}
        for kind, ops in self.prof.items():
            out[kind] = np.column_stack([par.sum(M @ x) for M in ops]) * u.velocity
        assert set(out) == set(PUBLISHED_FILES), sorted(out)     # the reader's table of kinds
        return out

    def write(self, n: int, keep: int = None) -> None:
        """Files of step n (suffix n - 1).  keep: the newest `keep` steps stay (a rolling window)."""
        data = self._sample()                       # collective
        if not self.root or self.dir is None:
            return
        self.dir.mkdir(parents=True, exist_ok=True)
        if not self.written:
            self._write_metadata()
        c = n - 1
        for name, arr in data.items():                 # each file atomically (temp + rename)
            buf = io.BytesIO()
            np.savetxt(buf, arr, fmt=FORMAT, delimiter=",")
            write_bytes_atomic(self.dir / f"{name}{c:06d}.csv", buf.getvalue())
        self.written.append(c)
        if keep is not None:
            while len(self.written) > keep:
                old = self.written.pop(0)
                for name in data:
                    f = self.dir / f"{name}{old:06d}.csv"
                    if f.exists():
                        f.unlink()

    def _write_metadata(self) -> None:
        u, g = self.u, self.case.groups
        write_json_atomic(self.dir / "alefsi_layout.json", {
            "layout": "published", "written_by": "alefsi", "Wo": g.Wo, "gamma": g.gamma,
            "beta": g.beta, "time_convention": "file NNNNNN holds the state at t = (NNNNNN+1) Dt",
            "units_SI": {"length_m": u.length, "stress_Pa": u.stress, "velocity_m_per_s": u.velocity},
            "units_assumed": u.assumed,
            "note": ("the case was given by its dimensionless groups: the paper's units (h0 = 45 um, "
                     "mu_f = 0.12 Pa s, omega = 17951.94 rad/s) stand in for SI") if u.assumed else ""})


def _assemble(form) -> float:
    import dolfin
    return float(dolfin.assemble(form))
