"""The O(beta) perturbation FEM: the periodic primary state and the streaming mean from the same
ALE-FSI forms as the time-domain runs, without time stepping (issue 12).

Unknowns w = (v, p, uhat) on the whole reference mesh, one mixed P1 space M.  Rows:
  v rows      fluid momentum (alefsi.fem.forms.fluid_residual: ALE Navier-Stokes, SUPG/PSPG, LSIC, outlet
              backflow, inlet traction) on the fluid + solid momentum (forms.solid_residual with
              u_s = uhat) on the solid;
  p rows      continuity (+ PSPG) on the fluid; p = 0 at solid vertices off the interface;
  uhat rows   mesh motion (forms.mesh_residual) at fluid vertices; at every solid vertex (interface
              included) the kinematic relation v = duhat/dt, node by node: what the time-domain runs
              impose as the Dirichlet data u_s of their mesh problem;
  Dirichlet   v = 0 on the walls, uhat = 0 on bottom/inlet/outlet (or only the normal component,
              mesh_bc="slip") and on the clamped solid sides; p = p_in on the inlet for "dirichlet-p".
The residual R(w, wdot; p_in) is the time-domain residual with d/dt as an argument (the time step
enters only tau_M: numerics.dt, equal to the time-domain run compared with).  With p_in = p0 cos T:
  order beta    (A + i B) w1hat = -b,  A = dR/dw, B = dR/dwdot at rest, b the inlet load at p0;
                w1(T) = Re[w1hat e^{iT}], wdot1(T) = Re[i w1hat e^{iT}];
  order beta^2  A <w2> = -<R2>, <R2> the cycle mean of the quadratic part of R at w1(T), evaluated for
                every term, the outlet backflow Min(a.n, 0) v included, as
                    <R2> = (1/M) sum_j R(s w1(T_j), s wdot1(T_j); s p0 cos T_j) / s^2,
                T_j = 2 pi j/M, M = 8: the linear part averages to zero exactly, so does the cubic
                part (frequencies 1 and 3), homogeneous quadratic pieces are exact, and the quartic
                part leaves O(s^2) (s = 1e-2: ~1e-9 relative; the nonlinearity at the true amplitude is
                O(beta)).
No time-discretisation and no transient error: the difference from the theory is the lubrication
approximation (and the discretisation in space); the difference from a time-domain run is its O(beta^2)
content and its time-stepping and transient error.  The mean is the mean at fixed REFERENCE points
(what the time-domain sampling and the published scripts report); at fixed spatial points it differs
by <uhat . grad p> (summary: P1_spatial_sim).  Serial only.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from alefsi.config.case import Case
from alefsi.config.numerics import Numerics
from alefsi.errors import InputError
from alefsi.fem.channel import ChannelProblem
from alefsi.fem.forms import (
    Kinematics,
    Material,
    Measures,
    fluid_residual,
    fluid_sum,
    mesh_residual,
    solid_residual,
)

__all__ = ["PerturbationSolver", "Perturbation", "N_PHASES", "AMPLITUDE"]

N_PHASES = 8          # phases of the cycle mean of the quadratic part
AMPLITUDE = 1e-2      # s: the state at which the quadratic part is sampled, relative to w1


@dataclass
class Perturbation:
    """The two solutions as dof vectors of M (scaled units) and the sampled reductions."""
    w1: np.ndarray          # complex: w1(T) = Re[w1 e^{iT}]
    w2: np.ndarray          # real: the cycle mean <w2> at reference points
    p_in: tuple             # (complex amplitude, mean) of the inlet pressure (scaled units)
    timings: dict


def _csr(A) -> sp.csr_matrix:
    import dolfin
    m = dolfin.as_backend_type(A).mat()
    indptr, indices, data = m.getValuesCSR()
    return sp.csr_matrix((data, indices, indptr), shape=m.getSize())


def _vec(b) -> np.ndarray:
    return b.get_local().copy()


def _factor(M: sp.csc_matrix):
    """scipy's SuperLU factors of a sparse system (real or complex).  (PETSc's SuperLU through
    petsc4py was 10 % faster but kept 20-30 MB per factorisation after every object was destroyed:
    a 192-case sweep grew to 24 GB and was killed; the real 2x2 block form of the complex system
    through PETSc was 2-3x slower.)"""
    return spla.splu(M, options={"SymmetricMode": True, "DiagPivotThresh": 0.01})


def _solve_real(M: sp.csr_matrix, rhs: np.ndarray) -> np.ndarray:
    """A real sparse system by scipy's SuperLU, as the complex one."""
    return _solve_complex(M.tocsc(), rhs)


def _solve_complex(M: sp.csc_matrix, rhs: np.ndarray) -> np.ndarray:
    """The complex first-order system by scipy's SuperLU."""
    return _factor(M).solve(rhs)


class PerturbationSolver:
    """Mesh, space, forms, conditions and the two linear solves of one mesh; `set_case` changes the
    material constants and the load without recompiling (a sweep over Wo at fixed gamma and eps)."""

    def __init__(self, case: Case, numerics: Numerics, channel: ChannelProblem = None, comm=None):
        import dolfin
        comm = dolfin.MPI.comm_world if comm is None else comm
        if dolfin.MPI.size(comm) > 1:
            raise InputError("the perturbation method is serial: run it without mpirun, or many "
                             "cases at once with `mpiexec -n N alefsi sweep --engine mpi`")
        dolfin.set_log_level(dolfin.LogLevel.WARNING)
        self.num = numerics
        self.fcp = {"quadrature_degree": numerics.quadrature_degree, "optimize": True}
        self.channel = ChannelProblem(case, numerics, comm=comm) if channel is None else channel
        self.cm, self.par = self.channel.cm, self.channel.par
        self.M, self.layout = self.channel.monolithic()
        self.w, self.wdot = dolfin.Function(self.M), dolfin.Function(self.M)
        self.p_in = dolfin.Constant(0.0)
        self._forms(case)
        self._rows()
        self.set_case(case)
        self.sampler = self.channel.sampler(self.layout, numerics.n_stations)

    # ------------------------------------------------------------------ set-up
    def _forms(self, case) -> None:
        import dolfin
        import ufl
        self.mat, dm = Material.of(case, self.num), Measures.of(self.cm)
        v, p, uhat, *p_s = ufl.split(self.w)             # (the mixed solid's p_s last)
        dvdt, _, vhat = ufl.split(self.wdot)[:3]
        w, q, w_m, *q_s = dolfin.TestFunctions(self.M)
        dt_stab = dolfin.Constant(self.num.stab_dt)
        fl = fluid_residual(Kinematics(uhat), self.mat, dm, v, p, dvdt, vhat, w, q, self.p_in, dt_stab,
                            end_bc=self.num.end_bc)
        fluid = fluid_sum(fl, self.num.backflow)
        solid = (solid_residual(self.mat, dm, uhat, dvdt, w, p_s[0], q_s[0]) if p_s
                 else solid_residual(self.mat, dm, uhat, dvdt, w))
        mesh = mesh_residual(dm, uhat, w_m)
        R = fluid + solid + mesh
        self.R = dolfin.Form(R, form_compiler_parameters=self.fcp)
        # the inflow rate int_inlet v.(-n) as a linear functional of w (flow control)
        self._inflow_form = dolfin.derivative(dolfin.dot(v, -dm.n_y) * dm.ds_in, self.w)
        # the three blocks of R, for the decomposition of the mean forcing (mean_parts)
        self.R_parts = {name: dolfin.Form(f, form_compiler_parameters=self.fcp)
                        for name, f in (("fluid", fluid), ("solid", solid), ("mesh", mesh))}
        # the outlet backflow piece alone (its share of the mean: alefsi.output.validity)
        self._backflow_form = dolfin.Form(fl["backflow"], form_compiler_parameters=self.fcp)
        self.A_form = dolfin.Form(dolfin.derivative(R, self.w), form_compiler_parameters=self.fcp)
        self.B_form = dolfin.Form(dolfin.derivative(R, self.wdot), form_compiler_parameters=self.fcp)

    def _rows(self) -> None:
        """Dirichlet rows (the channel problem's conditions of the monolithic layout; the inlet rows
        p = p_in per unit p_in) and the kinematic rows of the solid (ChannelProblem.kinematic_pairs)."""
        import dolfin
        bcs = self.channel.conditions(self.layout, dolfin.Constant(1.0))
        rows = set()
        for bc in bcs.homogeneous():
            rows.update(bc.get_boundary_values())
        self.inlet_rows = np.zeros(0, dtype=np.int64)       # p = p_in rows (per unit p_in: value 1)
        if bcs.inlet_pressure is not None:
            self.inlet_rows = np.array(sorted(bcs.inlet_pressure.get_boundary_values()), dtype=np.int64)
            rows.update(self.inlet_rows.tolist())
        self.kin_u, self.kin_v = self.channel.kinematic_pairs(self.layout, rows)
        self.bc_rows = np.array(sorted(rows), dtype=np.int64)
        n = self.M.dim()
        keep = np.ones(n)
        keep[self.bc_rows] = 0.0
        keep[self.kin_u] = 0.0
        self._keep = sp.diags(keep)
        self._K_A = sp.csr_matrix((np.ones(len(self.kin_u)), (self.kin_u, self.kin_v)), shape=(n, n))
        self._K_B = sp.csr_matrix((-np.ones(len(self.kin_u)), (self.kin_u, self.kin_u)), shape=(n, n))
        self._I_bc = sp.csr_matrix((np.ones(len(self.bc_rows)), (self.bc_rows, self.bc_rows)), shape=(n, n))

    def same_mesh(self, case: Case) -> bool:
        """Whether `case` has this solver's geometry (l, b0; h0 = 1): set_case can take it."""
        return (abs(self.cm.length - case.length) < 1e-12 * case.length
                and abs(self.cm.b0 - case.b0) < 1e-12 * case.b0)

    def set_case(self, case: Case) -> None:
        """Material constants and load of `case` (same mesh: same l, h0, b0)."""
        for name, c in (("length", self.cm.length), ("b0", self.cm.b0)):
            if abs(getattr(case, name) - c) > 1e-12 * max(c, 1.0):
                raise InputError(f"set_case: {name} {getattr(case, name)!r} differs from the mesh's {c!r}")
        form = self.num.solid_form_for(case.nu)
        if form != self.mat.form:
            raise InputError(f"set_case: nu = {case.nu:g} takes the {form} solid, this solver's "
                             f"forms are for the {self.mat.form} solid")
        self.case = case
        self.mat.assign(case)

    # ------------------------------------------------------------------ the two problems
    def _residual(self, w, wdot, p_in: float, form=None) -> np.ndarray:
        import dolfin
        self.w.vector().set_local(w)
        self.w.vector().apply("insert")
        self.wdot.vector().set_local(wdot)
        self.wdot.vector().apply("insert")
        self.p_in.assign(p_in)
        return _vec(dolfin.assemble(self.R if form is None else form))

    def mean_forcing(self, w1, form=None, p_hat=None) -> np.ndarray:
        """<R2> of the whole residual (or of one of its blocks, `form`) at the primary state w1 with
        the inlet pressure Re[p_hat e^{iT}] (default p0)."""
        s, n = AMPLITUDE, self.M.dim()
        p_hat = complex(self.case.p0) if p_hat is None else p_hat
        R2 = np.zeros(n)
        for j in range(N_PHASES):
            T = 2 * math.pi * j / N_PHASES
            e = np.exp(1j * T)
            R2 += self._residual(s * np.real(w1 * e), s * np.real(1j * w1 * e),
                                 s * float(np.real(p_hat * e)), form)
        return R2 / (N_PHASES * s ** 2)

    def mean_parts(self, w1) -> dict:
        """The cycle mean <w2> split by the block of the residual whose quadratic part drives it
        (fluid: advection, ALE geometry, stabilisation, backflow, inlet; solid: the material law's
        second order; mesh: the mesh-motion law's): the mean problem is linear in its forcing, so
        the parts add up to <w2> (pressure control)."""
        if self.case.control != "pressure":
            raise InputError("mean_parts: pressure control only")
        A, _, _ = self.operators()
        L2 = self._keep @ A + self._K_A + self._I_bc
        return {name: _solve_real(L2, -(self._keep @ self.mean_forcing(w1, form)))
                for name, form in self.R_parts.items()}

    def operators(self):
        """(A, B, b): the Jacobians at rest (no load) and the inlet load vector at p_in = p0."""
        import dolfin
        n = self.M.dim()
        self.inflow = _vec(dolfin.assemble(self._inflow_form))
        self.w.vector().zero()
        self.wdot.vector().zero()
        self.p_in.assign(0.0)
        A, B = self._jacobians()
        b = self._residual(np.zeros(n), np.zeros(n), self.case.p0)
        return A, B, b

    def _jacobians(self) -> tuple:
        """(dR/dw, dR/dwdot) as scipy CSR at the state in self.w, self.wdot, self.p_in."""
        import dolfin
        if not hasattr(self, "_tensors"):
            # assembled into the same two matrices every time: a matrix read by getValuesCSR is
            # never freed (petsc4py 3.18), so fresh ones grew a sweep by ~11 MB each
            comm = self.cm.mesh.mpi_comm()     # PETSc's default is the whole job (a collective)
            self._tensors = (dolfin.PETScMatrix(comm), dolfin.PETScMatrix(comm))
        A = _csr(dolfin.assemble(self.A_form, tensor=self._tensors[0]))
        B = _csr(dolfin.assemble(self.B_form, tensor=self._tensors[1]))
        return A, B

    def residual(self, w, wdot, p_in: float) -> np.ndarray:
        """R(w, wdot; p_in), every row (no row treatment): the residual a periodic solver evaluates
        at its phases."""
        return self._residual(w, wdot, p_in)

    def jacobians(self, w, wdot, p_in: float) -> tuple:
        """(dR/dw, dR/dwdot) as scipy CSR at (w, wdot; p_in)."""
        self._set_state(w, wdot, p_in)
        return self._jacobians()

    def _set_state(self, w, wdot, p_in: float) -> None:
        for f, x in ((self.w, w), (self.wdot, wdot)):
            f.vector().set_local(x)
            f.vector().apply("insert")
        self.p_in.assign(p_in)

    def solve(self) -> Perturbation:
        """Both orders.  Pressure control: p_in = p0 cos T.  Flow control (Appendix B): the inlet
        pressure is the unknown that makes the inlet flow rate q0 cos T (first order) and zero on
        average (the mean): a scalar Lagrange multiplier, one extra back-solve per order."""
        t0 = time.perf_counter()
        A, B, b = self.operators()
        t1 = time.perf_counter()
        keep, flow = self._keep, self.case.control == "flow"
        unit = -(keep @ b) / self.case.p0                    # the load per unit inlet pressure
        unit[self.inlet_rows] = 1.0                          # p = p_in on the inlet rows
        # order beta: rows of A + iB replaced by the Dirichlet and kinematic rows
        L1 = (keep @ (A + 1j * B) + self._K_A + 1j * self._K_B + self._I_bc).tocsc()
        x1 = _solve_complex(L1, unit.astype(complex))        # the response to p_in = e^{iT}
        p_hat = self.case.q0 / (self.inflow @ x1) if flow else complex(self.case.p0)
        w1 = p_hat * x1
        t2 = time.perf_counter()
        # order beta^2: the cycle mean of the quadratic part, at a small amplitude s
        R2 = self.mean_forcing(w1, p_hat=p_hat)
        t3 = time.perf_counter()
        self.mean_lu = _factor((keep @ A + self._K_A + self._I_bc).tocsc())   # kept: backflow_part
        if flow:                                             # <p_in2> so that the mean flux is zero
            y, x2 = (self.mean_lu.solve(r) for r in (-(keep @ R2), unit))
            p_mean = -(self.inflow @ y) / (self.inflow @ x2)
            w2 = y + p_mean * x2
        else:
            p_mean, w2 = 0.0, self.mean_lu.solve(-(keep @ R2))
        t4 = time.perf_counter()
        return Perturbation(w1=w1, w2=w2, p_in=(p_hat, float(p_mean)),
                            timings={"assemble_s": t1 - t0, "first_order_s": t2 - t1,
                                     "mean_forcing_s": t3 - t2, "mean_s": t4 - t3})

    def backflow_part(self, pert: Perturbation):
        """The part of the mean <w2> that the outlet backflow term's quadratic mean drives (the mean
        problem is linear in its forcing; pressure control, backflow on; else None)."""
        if not self.num.backflow or self.case.control != "pressure":
            return None
        R2b = self.mean_forcing(pert.w1, self._backflow_form, p_hat=pert.p_in[0])
        return self.mean_lu.solve(-(self._keep @ R2b))

    # ------------------------------------------------------------------ reductions
    def spatial_correction(self, w1):
        """(f, DG): <uhat . grad p> of the primary state w1 as a DG1 Function f on the space DG (the
        mean at fixed spatial points is the reference-point mean <p2> minus it; the caller samples
        f with a line-average operator of DG, as p is sampled)."""
        import dolfin
        if not hasattr(self, "_DG"):
            # the L2 projection onto DG1 is cell-local: one LocalSolver, built once per mesh
            # (dolfin.project assembled and factorised a global system every call, and its PETSc
            # LU kept ~20 MB each time)
            self._DG = DG = dolfin.FunctionSpace(self.cm.mesh, "DG", 1)
            self._w1r, self._w1i = dolfin.Function(self.M), dolfin.Function(self.M)
            _, p_r, u_r = dolfin.split(self._w1r)[:3]      # (the mixed solid's p_s last)
            _, p_i, u_i = dolfin.split(self._w1i)[:3]
            # <Re[u e^{iT}] . Re[grad p e^{iT}]> = (u_r . grad p_r + u_i . grad p_i) / 2
            expr = 0.5 * (dolfin.dot(u_r, dolfin.grad(p_r)) + dolfin.dot(u_i, dolfin.grad(p_i)))
            q, r = dolfin.TrialFunction(DG), dolfin.TestFunction(DG)
            self._dg_solver = dolfin.LocalSolver(q * r * dolfin.dx, expr * r * dolfin.dx)
            self._dg_solver.factorize()
        for f, x in ((self._w1r, w1.real), (self._w1i, w1.imag)):
            f.vector().set_local(x)
            f.vector().apply("insert")
        out = dolfin.Function(self._DG)
        self._dg_solver.solve_local_rhs(out)
        return out, self._DG
