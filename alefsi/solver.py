"""Quasi-direct ALE-FSI solver (paper Sec. "Implementation in FEniCS").

Per backward-Euler step: (i) fluid-structure Newton for (v, p) with the mesh held fixed, (ii) Newton
for the mesh motion uhat, repeated until the assembled fluid-structure residual (BC rows removed,
l2 norm) drops below coupling_rtol times its value at the start of the step (or below an absolute
floor scaled by the inlet load).  Failures raise `SolverError`; nothing falls through silently.

Public API: `simulate(case, numerics=None, out=None, quiet=False, compare=True, resume=False)
-> RunResult` and `resume(run_dir)`; the time loop itself is alefsi.timeloop.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from .case import Case, Numerics, PRESETS
from .mesh import Ids

__all__ = ["SolverError", "RunResult", "simulate", "resume", "FSISolver"]


class SolverError(RuntimeError):
    """Newton or coupling failure, with the step, time and residual history of the failing step."""

    def __init__(self, msg, step=None, time=None, history=None):
        self.step, self.time, self.history = step, time, list(history or [])
        hist = ", ".join(f"{r:.3e}" for r in self.history)
        super().__init__(f"{msg} (step {step}, t = {time}, residual history [{hist}])")


@dataclass
class RunResult:
    """Reduced results of one run. Scalings: P = p/p0, U = u/(beta h0), Q = q l mu_f/(p0 h0^3)."""
    run_dir: Optional[Path]
    summary: dict
    Z: np.ndarray
    times: np.ndarray            # t_n = n dt (scaled time = phase T)
    P: np.ndarray                # (n_steps, n_stations) height-averaged pressure / p0
    UY: np.ndarray               # (n_steps, n_stations) interface u_y / (beta h0)
    UZ: np.ndarray
    Q_in: np.ndarray             # (n_steps,)
    Q_out: np.ndarray
    P1_sim: np.ndarray = field(default=None)     # <P>/(beta p0) over the last cycle
    P0_sim: np.ndarray = field(default=None)     # complex first harmonic of P/p0 (P ~ Re[P0 e^{iT}])
    UY1_sim: np.ndarray = field(default=None)    # <u_y>/(beta^2 h0) = <U_Y>/beta
    UZ1_sim: np.ndarray = field(default=None)
    UY_T0: np.ndarray = field(default=None)      # U_Y at T = 0 (end of the last cycle)
    UZ_T0: np.ndarray = field(default=None)


def _wrap_newton(solver, what, step, t, history, **kw):
    try:
        its, converged = solver.solve(**kw)
    except RuntimeError as exc:
        first = str(exc).strip().splitlines()
        reason = next((ln for ln in first if "Reason" in ln), first[-1] if first else "")
        raise SolverError(f"{what} Newton solver failed: {reason.strip()}", step, t, history) from None
    if not converged:
        raise SolverError(f"{what} Newton solver did not converge", step, t, history)
    return int(its)


class FSISolver:
    """Holds the mesh, spaces, forms, boundary conditions and solvers of one case."""

    def __init__(self, case: Case, numerics: Numerics):
        import dolfin
        from .forms import build_forms
        from .mesh import build_mesh
        self.case, self.num = case, numerics
        self.fcp = {"quadrature_degree": numerics.quadrature_degree, "optimize": True}
        from .parallel import Par
        self.cm = cm = build_mesh(case, numerics)
        mesh = cm.mesh
        self.par = par = Par(mesh.mpi_comm())
        if not par.serial and numerics.newton == "reuse-lu" and numerics.lu_method not in ("mumps",):
            raise ValueError(f"lu_method {numerics.lu_method!r} is a serial LU package: under MPI use "
                             f"lu_method='mumps' (--lu-method mumps)")
        cell = mesh.ufl_cell()
        V_el = dolfin.VectorElement("CG", cell, 1)
        Q_el = dolfin.FiniteElement("CG", cell, 1)
        self.W = W = dolfin.FunctionSpace(mesh, dolfin.MixedElement([V_el, Q_el]))
        self.Vm = Vm = dolfin.VectorFunctionSpace(mesh, "CG", 1)
        self.vp, self.vp_old = dolfin.Function(W), dolfin.Function(W)
        self.vp_old2 = dolfin.Function(W)           # second history level (BDF2)
        self.uhat, self.uhat_old = dolfin.Function(Vm, name="uhat"), dolfin.Function(Vm)
        self.uhat_old2 = dolfin.Function(Vm)        # two steps back (mesh predictor, BDF2)
        self.us_target = dolfin.Function(Vm)        # u_s from the scheme on the solid (Dirichlet data)
        self.v_m = dolfin.Function(Vm)
        self.to_Vm = dolfin.FunctionAssigner(Vm, W.sub(0))
        self.dt = dolfin.Constant(numerics.dt)
        self.p_in = dolfin.Constant(0.0)
        from .schemes import scheme
        self.scheme = scheme(numerics.scheme)
        self.a = tuple(dolfin.Constant(c) for c in self.scheme.coefficients(1))
        self.forms = build_forms(cm, case, numerics, W, Vm, self.vp, self.vp_old, self.uhat,
                                 self.uhat_old, self.dt, self.p_in, vp_old2=self.vp_old2,
                                 uhat_old2=self.uhat_old2, ddt_coeffs=self.a)

        # ---- boundary conditions
        zero2 = dolfin.Constant((0.0, 0.0))
        h0 = case.h0
        tol = 1e-8 * (case.h0 + case.b0)
        self.bcs_fs = [dolfin.DirichletBC(W.sub(0), zero2, cm.facets, i)
                       for i in (Ids.BOTTOM, Ids.SOLID_LEFT, Ids.SOLID_RIGHT, Ids.SOLID_TOP)]
        # The pressure has no equation in the solid: pin it to 0 at solid vertices off the interface
        # (exact and cheap; a penalty would perturb the interface rows).
        solid_interior = dolfin.CompiledSubDomain("x[1] > h0 + tol", h0=h0, tol=tol)
        self.bcs_fs.append(dolfin.DirichletBC(W.sub(1), dolfin.Constant(0.0), solid_interior,
                                              "pointwise"))
        if numerics.inlet == "dirichlet-p":
            self.bcs_fs.append(dolfin.DirichletBC(W.sub(1), self.p_in, cm.facets, Ids.INLET))
        self.bcs_fs_hom = []
        for bc in self.bcs_fs:
            b = dolfin.DirichletBC(bc)
            b.homogenize()
            self.bcs_fs_hom.append(b)
        solid_closure = dolfin.CompiledSubDomain("x[1] > h0 - tol", h0=h0, tol=tol)
        self.bcs_mesh = [dolfin.DirichletBC(Vm, zero2, cm.facets, i)
                         for i in (Ids.BOTTOM, Ids.INLET, Ids.OUTLET)]
        self.bcs_mesh.append(dolfin.DirichletBC(Vm, self.us_target, solid_closure, "pointwise"))
        n_pinned = par.isum(len(self.bcs_fs[4].get_boundary_values()))
        n_solid_mesh = par.isum(len(self.bcs_mesh[-1].get_boundary_values()))
        if n_pinned == 0 or n_solid_mesh == 0:
            raise RuntimeError(f"boundary conditions found no dofs (pressure pin {n_pinned}, "
                               f"solid mesh dofs {n_solid_mesh})")

        # ---- scales for the tolerances: the inlet load vector at p_in = p0
        self.p_in.assign(case.p0)
        b = dolfin.assemble(self.forms.pieces["inlet_traction"], form_compiler_parameters=self.fcp)
        self.r_scale = float(b.norm("l2"))
        self.p_in.assign(0.0)
        if not self.r_scale > 0:
            raise RuntimeError("inlet load vector is zero: inlet facets not found")

        # ---- solvers
        self.mesh_atol = max(1e-14, 1e-9 * case.beta * case.h0) * math.sqrt(Vm.dim())
        self.reuse = numerics.newton == "reuse-lu"
        if self.reuse:
            # Kept LU factors (alefsi.newton): one factorisation for each block, reused across
            # Newton iterations, coupling iterations and steps.  Same tolerance logic as below; the
            # mesh block converges on its residual (moduli 1, so residual ~ displacement) with the
            # same absolute tolerance 1e-9 beta h0 per dof.
            from .newton import ReusedLUNewton
            kw = dict(form_compiler_parameters=self.fcp, lu_method=numerics.lu_method,
                      max_iter=numerics.newton_max_iter, refactor_ratio=numerics.refactor_ratio)
            inner = numerics.inner_rtol or numerics.newton_rtol
            self.fs_solver = ReusedLUNewton(self.forms.R_fs, self.forms.J_fs, self.vp, self.bcs_fs,
                                            rtol=inner,
                                            atol=numerics.newton_atol * self.r_scale, **kw)
            self.mesh_solver = ReusedLUNewton(self.forms.R_mesh, self.forms.J_mesh, self.uhat,
                                              self.bcs_mesh, rtol=inner,
                                              atol=self.mesh_atol, **kw)
        else:
            self.fs_solver = self._newton(self.forms.R_fs, self.vp, self.bcs_fs, self.forms.J_fs)
            self.mesh_solver = self._newton(self.forms.R_mesh, self.uhat, self.bcs_mesh,
                                            self.forms.J_mesh)
            # Mesh motion: its residual has no natural scale, so converge on the Newton increment
            # (|du_k| <= newton_rtol |du_0|, or |du_k| <= 1e-9 beta h0 per dof, with a 1e-14
            # round-off floor measured on stiff probes).
            mprm = self.mesh_solver.parameters["newton_solver"]
            mprm["convergence_criterion"] = "incremental"
            mprm["absolute_tolerance"] = self.mesh_atol
            if numerics.inner_rtol is not None:
                for sol in (self.fs_solver, self.mesh_solver):
                    sol.parameters["newton_solver"]["relative_tolerance"] = numerics.inner_rtol
        self.r_floor = self._roundoff_floor()
        self.sizes = {"cells": par.isum(mesh.num_cells()),
                      "cells_fluid": par.isum(np.sum(cm.cells.array() == Ids.FLUID)),
                      "cells_solid": par.isum(np.sum(cm.cells.array() == Ids.SOLID)),
                      "dofs_fs": W.dim(), "dofs_mesh": Vm.dim(), "hmin": par.min(mesh.hmin()),
                      "hmax": -par.min(-mesh.hmax()), "mpi_ranks": par.size}
        if par.serial:
            self.sizes["vertices"] = mesh.num_vertices()

    def _roundoff_floor(self) -> float:
        if self.reuse:
            return self._roundoff_floor_reuse()
        return self._roundoff_floor_dolfin()

    def _roundoff_floor_reuse(self) -> float:
        """As _roundoff_floor_dolfin, with 3 full Newton iterations of the kept-LU solver."""
        from .newton import NewtonError
        s = self.fs_solver
        saved = (s.rtol, s.atol, s.max_iter, s.max_age)
        s.rtol, s.atol, s.max_iter, s.max_age = 1e-300, 1e-300, 3, 1
        self.p_in.assign(self.case.p0)
        try:
            try:
                s.solve()
            except NewtonError:
                pass                          # stops at max_iter on purpose
            floor = self.fs_residual_norm()
        finally:
            s.rtol, s.atol, s.max_iter, s.max_age = saved
            self._reset_after_probe()
        return self._checked_floor(floor)

    def _roundoff_floor_dolfin(self) -> float:
        """Residual level Newton can reach on this problem (conditioning-limited round-off).

        Measured once: a few Newton iterations for the first step from rest at p_in = p0; the
        state is reset afterwards.  Tolerances below 10x this level would stall (seen on stiff
        solids), so the Newton/coupling absolute floors never go below it."""
        prm = self.fs_solver.parameters["newton_solver"]
        saved = (prm["absolute_tolerance"], prm["relative_tolerance"], prm["maximum_iterations"],
                 prm["error_on_nonconvergence"])
        prm["absolute_tolerance"], prm["relative_tolerance"] = 1e-300, 1e-300
        prm["maximum_iterations"], prm["error_on_nonconvergence"] = 3, False
        import dolfin
        self.p_in.assign(self.case.p0)
        level = dolfin.get_log_level()
        dolfin.set_log_level(dolfin.LogLevel.ERROR)      # the probe stops at max iterations on purpose
        try:
            self.fs_solver.solve()
            floor = self.fs_residual_norm()
        finally:
            (prm["absolute_tolerance"], prm["relative_tolerance"], prm["maximum_iterations"],
             prm["error_on_nonconvergence"]) = saved
            dolfin.set_log_level(dolfin.LogLevel(level) if isinstance(level, int) else level)
            self._reset_after_probe()
        return self._checked_floor(floor)

    def _reset_after_probe(self) -> None:
        """Back to rest after a round-off probe: no load, zero velocity/pressure history."""
        self.p_in.assign(0.0)
        self.vp.vector().zero()
        self.vp_old.vector().zero()

    @staticmethod
    def _checked_floor(floor: float) -> float:
        if not math.isfinite(floor):
            raise RuntimeError("round-off probe of the fluid-structure Newton solver diverged")
        return max(floor, 1e-300)

    def _newton(self, R, u, bcs, J):
        import dolfin
        problem = dolfin.NonlinearVariationalProblem(R, u, bcs, J, form_compiler_parameters=self.fcp)
        solver = dolfin.NonlinearVariationalSolver(problem)
        prm = solver.parameters["newton_solver"]
        prm["relative_tolerance"] = self.num.newton_rtol
        prm["absolute_tolerance"] = self.num.newton_atol * self.r_scale
        prm["maximum_iterations"] = self.num.newton_max_iter
        prm["error_on_nonconvergence"] = True
        prm["linear_solver"] = self.num.linear_solver
        prm["report"] = False
        return solver

    def snapshot(self):
        """Vertex values on the reference mesh (scaled units): p, v_z, v_y, u_z, u_y + topology.

        Collective under MPI: rank 0 gets every rank's part (vertices on partition boundaries appear
        once per rank, which triangulation plots do not mind); other ranks get None."""
        mesh = self.cm.mesh
        nv = mesh.num_vertices()
        v_f, p_f = self.vp.split(deepcopy=True)
        vv = v_f.compute_vertex_values(mesh).reshape(2, nv)
        uu = self.uhat.compute_vertex_values(mesh).reshape(2, nv)
        snap = {"coordinates": mesh.coordinates().copy(), "triangles": mesh.cells().astype(np.int64),
                "cell_domain": self.cm.cells.array().astype(np.int64),
                "p": p_f.compute_vertex_values(mesh), "vz": vv[0], "vy": vv[1],
                "uz": uu[0], "uy": uu[1]}
        if self.par.serial:
            return snap
        parts = self.par.comm.gather(snap, root=0)
        if not self.par.root:
            return None
        offsets = np.cumsum([0] + [len(q["coordinates"]) for q in parts[:-1]])
        out = {k: np.concatenate([q[k] for q in parts]) for k in snap if k != "triangles"}
        out["triangles"] = np.concatenate([q["triangles"] + o for q, o in zip(parts, offsets)])
        return out

    def fs_residual_norm(self) -> float:
        import dolfin
        b = dolfin.assemble(self.forms.R_fs, form_compiler_parameters=self.fcp)
        for bc in self.bcs_fs_hom:
            bc.apply(b)
        return float(b.norm("l2"))

    def update_solid_target(self) -> None:
        """uhat = u_s on the solid (eq:ale_fsi_coupling_u): u_s = (dt v - a1 uhat_n - a2 uhat_{n-1})/a0
        (backward Euler: uhat_old + dt v)."""
        a0, a1, a2 = (float(c) for c in self.a)
        self.to_Vm.assign(self.v_m, self.vp.sub(0))
        us = float(self.dt) * self.v_m.vector().get_local() - a1 * self.uhat_old.vector().get_local()
        if a2 != 0.0:
            us -= a2 * self.uhat_old2.vector().get_local()
        self.us_target.vector().set_local(us / a0)
        self.us_target.vector().apply("insert")

    def set_theory_state(self) -> None:
        """Start from the theory's periodic primary state at t = 0 (init="theory")."""
        import dolfin
        from theory.womersley import profiles
        import theory
        case, cm = self.case, self.cm
        d = case.groups
        l, h0, b0, p0, beta = case.length, case.h0, case.b0, case.p0, case.beta
        pr = theory.primary(d.Wo, d.gamma, d.theta, d.vartheta, control=d.control, Z=np.linspace(0, 1, 5),
                            uz_shear=d.uz_shear, uz_grad=d.uz_grad).profile
        tol = 1e-8 * (h0 + b0)

        def fields(coords):
            z, y = coords[:, 0], coords[:, 1]
            Z = np.clip(z / l, 0.0, 1.0)
            fluid = y <= h0 + tol
            Y = np.clip(y / h0, 0.0, 1.0)
            phi, _, Phi = profiles(d.Wo, Y)
            dP, d2P, P = pr.dP(Z), pr.d2P(Z), pr.P(Z)
            UY, UZ = pr.UY(Z), pr.UZ(Z, d.uz_shear, d.uz_grad)
            s = np.where(fluid, Y, (h0 + b0 - y) / b0)          # linear extension of the interface
            uz, uy = s * beta * h0 * UZ.real, s * beta * h0 * UY.real
            vz = np.where(fluid, p0 * h0 ** 2 / l * np.real(phi * -dP), s * beta * h0 * np.real(1j * UZ))
            vy = np.where(fluid, p0 * h0 ** 3 / l ** 2 * np.real(Phi * d2P), s * beta * h0 * np.real(1j * UY))
            p = np.where(fluid, p0 * P.real, 0.0)
            return uz, uy, vz, vy, p

        # owned dofs: dofs() are global indices, get_local/tabulate_dof_coordinates start at the
        # first owned one (offset 0 in serial)
        W, Vm = self.W, self.Vm
        X = W.tabulate_dof_coordinates().reshape(-1, 2)
        x = self.vp.vector().get_local()
        off = self.vp.vector().local_range()[0]
        for (i, j, k) in ((0, 0, 2), (0, 1, 3), (1, None, 4)):
            sub = W.sub(i) if j is None else W.sub(i).sub(j)
            dofs = np.asarray(sub.dofmap().dofs()) - off
            x[dofs] = fields(X[dofs])[k]
        self.vp.vector().set_local(x); self.vp.vector().apply("insert")
        Xm = Vm.tabulate_dof_coordinates().reshape(-1, 2)
        m = self.uhat.vector().get_local()
        off = self.uhat.vector().local_range()[0]
        for j in (0, 1):
            dofs = np.asarray(Vm.sub(j).dofmap().dofs()) - off
            m[dofs] = fields(Xm[dofs])[j]
        self.uhat.vector().set_local(m); self.uhat.vector().apply("insert")
        from .mesh import Ids
        zero2 = dolfin.Constant((0.0, 0.0))
        for i in (Ids.BOTTOM, Ids.INLET, Ids.OUTLET, Ids.SOLID_LEFT, Ids.SOLID_RIGHT, Ids.SOLID_TOP):
            dolfin.DirichletBC(Vm, zero2, cm.facets, i).apply(self.uhat.vector())
        for bc in self.bcs_fs:
            if bc is not self.bcs_fs[-1] or self.num.inlet == "neumann":
                bc.apply(self.vp.vector())

    @property
    def factorizations(self) -> dict:
        """LU factorisations so far (reuse-lu only; the faithful path factorises every iteration)."""
        if not self.reuse:
            return {}
        return {"fs": self.fs_solver.n_factorizations, "mesh": self.mesh_solver.n_factorizations}

    def _set_scheme(self, n: int) -> None:
        self._set_coefficients(self.scheme.coefficients(n))

    def _set_coefficients(self, coeffs) -> None:
        if any(float(c) != v for c, v in zip(self.a, coeffs)):
            for c, v in zip(self.a, coeffs):
                c.assign(v)
            if self.reuse:                     # the Jacobian changed (a0 enters it)
                self.fs_solver.invalidate()

    # ------------------------------------------------------------------ state (checkpoints, retries)
    def get_state(self) -> dict:
        """Copies of every time level (alefsi.checkpoint.STATE_FIELDS) as numpy arrays."""
        from .checkpoint import STATE_FIELDS
        return {f: getattr(self, f).vector().get_local().copy() for f in STATE_FIELDS}

    def set_state(self, state: dict) -> None:
        from .checkpoint import STATE_FIELDS
        for f in STATE_FIELDS:
            vec = getattr(self, f).vector()
            vec.set_local(np.asarray(state[f], dtype=float))
            vec.apply("insert")

    def state_sizes(self) -> dict:
        from .checkpoint import STATE_FIELDS
        return {f: getattr(self, f).vector().local_size() for f in STATE_FIELDS}

    def invalidate(self) -> None:
        """Renew kept LU factors at the next solve (checkpoints, after dt changes)."""
        if self.reuse:
            self.fs_solver.invalidate()
            self.mesh_solver.invalidate()

    def set_counters(self, c: dict) -> None:
        if self.reuse and c:
            self.fs_solver.n_factorizations = int(c.get("fs", 0))
            self.mesh_solver.n_factorizations = int(c.get("mesh", 0))

    def min_det_F(self):
        """(min over cells of det F, cell index, its midpoint) for x = y + uhat.

        P1 mesh displacement: F = I + grad uhat is constant per triangle and det F is the ratio of
        the deformed to the reference signed area, exact.  Fluid and solid alike (uhat = u_s on the
        solid)."""
        if not hasattr(self, "_tri"):
            import dolfin
            mesh = self.cm.mesh
            self._tri = mesh.cells().astype(np.int64)
            self._y = mesh.coordinates().copy()
            self._v2d = dolfin.vertex_to_dof_map(self.Vm).reshape(-1, 2)
            self._area0 = self._signed_area(self._y)
        u = self.par.local_values(self.uhat)[self._v2d]
        J = self._signed_area(self._y + u) / self._area0
        if len(J):
            i = int(np.argmin(J))
            J_min, mid = float(J[i]), tuple(self._y[self._tri[i]].mean(axis=0))
        else:                                  # a rank without cells
            i, J_min, mid = -1, float("inf"), (float("nan"), float("nan"))
        if not self.par.serial:                # the global minimum and where it is
            J_min, i, mid = min(self.par.comm.allgather((J_min, i, mid)))
        return J_min, i, np.asarray(mid)

    def _signed_area(self, x):
        a, b, c = x[self._tri[:, 0]], x[self._tri[:, 1]], x[self._tri[:, 2]]
        return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))

    def check_state(self, n: int, t: float, history) -> float:
        """NaN/Inf in (v, p) or uhat, or an inverted element (det F <= 0): SolverError at this step."""
        for name, f in (("velocity/pressure", self.vp), ("mesh displacement", self.uhat)):
            bad = self.par.isum(np.sum(~np.isfinite(f.vector().get_local())))   # same on every rank
            if bad:
                raise SolverError(f"{name} holds {bad} NaN/Inf values", n, t, history)
        J, i, mid = self.min_det_F()
        if not J > 0.0:
            where = "solid" if mid[1] > self.case.h0 else "fluid"
            raise SolverError(f"inverted element: det F = {J:.3e} in a {where} cell at (z, y) = "
                              f"({mid[0]:.4g}, {mid[1]:.4g}) h0", n, t, history)
        return J

    # ------------------------------------------------------------------ time steps
    def _shift_history(self) -> None:
        self.vp_old2.assign(self.vp_old)
        self.vp_old.assign(self.vp)
        self.uhat_old2.assign(self.uhat_old)
        self.uhat_old.assign(self.uhat)

    def _predict_mesh(self) -> None:
        """Mesh predictor: linear extrapolation uhat = 2 uhat_n - uhat_{n-1} (saves ~1 coupling
        iteration; the converged state does not depend on it)."""
        self.uhat.vector().axpy(1.0, self.uhat_old.vector())
        self.uhat.vector().axpy(-1.0, self.uhat_old2.vector())

    def step(self, n: int, t: float) -> dict:
        """Advance from t - dt to t; returns iteration counts, the residual history and min det F."""
        self.p_in.assign(self.case.p0 * math.cos(t))
        self._set_scheme(n)
        self._shift_history()
        if n > 1:
            self._predict_mesh()
        info = self._couple(n, t)
        info["min_det_F"] = self.check_state(n, t, info["history"])
        return info

    def substeps(self, n: int, t: float, m: int) -> dict:
        """Recovery of step n: m backward-Euler sub-steps of dt/m from t - dt to t.

        Afterwards the history levels are those of a regular step (vp_old = state at t - dt), so the
        next regular step of the scheme (BDF2 included) sees uniformly spaced levels."""
        dt = self.num.dt
        vp_prev, vp_prev2 = self.vp.vector().copy(), self.vp_old.vector().copy()
        uhat_prev, uhat_prev2 = self.uhat.vector().copy(), self.uhat_old.vector().copy()
        t0 = t - dt
        self.dt.assign(dt / m)
        self._set_coefficients(self.scheme_be)
        self.invalidate()
        total = {"coupling": 0, "newton_fs": 0, "newton_mesh": 0, "history": [], "substeps": m,
                 "min_det_F": float("inf")}
        try:
            for j in range(1, m + 1):
                tj = t0 + j * dt / m
                self.p_in.assign(self.case.p0 * math.cos(tj))
                self._shift_history()
                if j > 1:
                    self._predict_mesh()
                info = self._couple(n, tj)
                total["min_det_F"] = min(total["min_det_F"], self.check_state(n, tj, info["history"]))
                for k in ("coupling", "newton_fs", "newton_mesh"):
                    total[k] += info[k]
                total["history"] += info["history"]
        finally:
            self.dt.assign(dt)
            self.invalidate()
        # the levels a regular step would leave: u^{n-1} and u^{n-2}
        for f, v in ((self.vp_old, vp_prev), (self.vp_old2, vp_prev2), (self.uhat_old, uhat_prev),
                     (self.uhat_old2, uhat_prev2)):
            f.vector().zero()
            f.vector().axpy(1.0, v)
        return total

    @property
    def scheme_be(self) -> tuple:
        from .schemes import SCHEMES
        return SCHEMES["be"].a

    def _couple(self, n: int, t: float) -> dict:
        """Quasi-direct coupling iterations at the current p_in, dt and scheme coefficients."""
        num = self.num
        # reuse-lu: the fluid-structure solver's own residual evaluation serves the coupling test and
        # the next Newton start (one assembly fewer per coupling iteration); with a Dirichlet inlet
        # pressure the iterate changes when the conditions are applied, so no sharing there.
        share = self.reuse and num.inlet == "neumann"
        resid = self.fs_solver.residual if share else self.fs_residual_norm
        kw = {"residual_current": True} if share else {}
        r0 = resid()
        history = [r0]
        if not math.isfinite(r0):
            raise SolverError("fluid-structure residual is not finite at the start of the step", n, t,
                              history)
        # Newton absolute tolerance scaled to this step's residual: later coupling iterations start
        # close to convergence, where a relative test alone would stall at round-off.
        fs_atol = max(num.newton_atol * self.r_scale, num.newton_rtol * r0, 10.0 * self.r_floor)
        if self.reuse:
            self.fs_solver.atol = fs_atol
        else:
            self.fs_solver.parameters["newton_solver"]["absolute_tolerance"] = fs_atol
        floor = max(num.coupling_atol * self.r_scale, 10.0 * self.r_floor)
        newton_fs = newton_mesh = 0
        for k in range(1, num.coupling_max_iter + 1):
            newton_fs += _wrap_newton(self.fs_solver, "fluid-structure", n, t, history, **kw)
            self.update_solid_target()
            newton_mesh += _wrap_newton(self.mesh_solver, "mesh-motion", n, t, history)
            r = resid()
            history.append(r)
            if not math.isfinite(r):
                raise SolverError("fluid-structure residual is not finite", n, t, history)
            if r <= num.coupling_rtol * r0 or r <= floor:
                return {"coupling": k, "newton_fs": newton_fs, "newton_mesh": newton_mesh,
                        "history": history}
        raise SolverError(f"coupling did not converge in {num.coupling_max_iter} iterations "
                          f"(rtol {num.coupling_rtol:g}, floor {floor:.3e})", n, t, history)


def simulate(case: Case, numerics: Optional[Numerics] = None, out=None, quiet: bool = False,
             compare: bool = True, resume: bool = False) -> RunResult:
    """Run the ALE-FSI model for `case` with `numerics` (default preset 'coarse'; preset 'fast' is the
    fast path: BDF2, kept LU factors, stop on cycle convergence).

    out: run directory (run.json, summary.json, series.npz, snapshot_T0.npz, run.log, checkpoint.npz
         while running, fields*.xdmf if asked); None writes nothing.
    compare: add theory-vs-simulation RMSEs (alefsi.compare) to the summary.
    resume: continue the killed run in `out` from its checkpoint (case and numerics must be those of
         its run.json; `alefsi.resume(out)` reads them for you).
    The time loop, checkpoints and step recovery are in alefsi.timeloop.
    """
    from .timeloop import run
    return run(case, numerics, out=out, quiet=quiet, compare=compare, resume=resume)


def resume(run_dir, quiet: bool = False, compare: bool = True) -> RunResult:
    """Continue a killed run from run_dir/checkpoint.npz with the inputs of run_dir/run.json."""
    from .checkpoint import read_run_input
    case, num = read_run_input(run_dir)
    return simulate(case, num, out=run_dir, quiet=quiet, compare=compare, resume=True)
