"""Quasi-direct ALE-FSI solver of one case (paper Sec. "Implementation in FEniCS").

Per step: (i) fluid-structure Newton for (v, p) with the mesh held fixed, (ii) the solid
displacement u_s as Dirichlet data of the mesh, (iii) Newton for the mesh motion uhat, repeated until
the assembled fluid-structure residual (BC rows removed, l2 norm) drops below coupling_rtol times
its value at the start of the step (or below an absolute floor scaled by the inlet load).  Failures
raise `SolverError`; nothing falls through silently.

`FSISolver` holds the spaces, time levels, forms, named boundary conditions and the two Newton
solvers (alefsi.timedomain.newton), and advances one step.  The theory start (alefsi.timedomain.initial), the health
checks (alefsi.fem.health) and the field snapshot (alefsi.fem.snapshot) are their own units; the run --
time loop, recovery, checkpoints, outputs -- is alefsi.timedomain.loop.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

from alefsi.config.case import Case, Numerics
from alefsi.errors import NewtonError, SolverError
from alefsi.fem.mesh import Ids

__all__ = ["SolverError", "FSISolver", "BoundaryConditions"]


@dataclass
class BoundaryConditions:
    """The Dirichlet conditions by name (alefsi.fem.mesh.Ids for the boundaries).

    walls          v = 0 on the rigid bottom and the clamped solid sides and top
    pressure_pin   p = 0 at solid vertices off the interface (the pressure has no equation there;
                   exact and cheap, a penalty would perturb the interface rows)
    inlet_pressure p = p_in on the inlet (inlet="dirichlet-p", the published scripts'), else None
    mesh_fixed     uhat = 0 on the bottom, inlet and outlet (mesh_bc="fixed"), or only the normal
                   component (mesh_bc="slip", the published scripts': the mesh slides along them)
    mesh_solid     uhat = u_s at every solid vertex, interface included (eq:ale_fsi_coupling_u)
    p_in           the inlet pressure (a Constant)
    """
    walls: list
    pressure_pin: object
    inlet_pressure: Optional[object]
    mesh_fixed: list
    mesh_solid: object
    p_in: object

    @property
    def fs(self) -> list:
        inlet = [self.inlet_pressure] if self.inlet_pressure is not None else []
        return [*self.walls, self.pressure_pin, *inlet]

    @property
    def mesh(self) -> list:
        return [*self.mesh_fixed, self.mesh_solid]

    def fs_weights(self, units) -> list:
        """(bc, weight) of the published scripts' SI norm, relative to the momentum rows (N/m):
        pressure rows in Pa (weight 1/h0[m]), velocity rows in m/s (weight 1/mu_f[Pa s])."""
        inlet = [self.inlet_pressure] if self.inlet_pressure is not None else []
        w_v, w_p = units.velocity / units.residual, units.stress / units.residual
        return [(bc, w_v) for bc in self.walls] + [(bc, w_p) for bc in (self.pressure_pin, *inlet)]

    @classmethod
    def build(cls, cm, case, W, Vm, p_in, us_target, inlet: str,
              mesh_bc: str = "fixed") -> "BoundaryConditions":
        import dolfin
        zero2 = dolfin.Constant((0.0, 0.0))
        h0, tol = case.h0, 1e-8 * (case.h0 + case.b0)
        walls = [dolfin.DirichletBC(W.sub(0), zero2, cm.facets, i)
                 for i in (Ids.BOTTOM, Ids.SOLID_LEFT, Ids.SOLID_RIGHT, Ids.SOLID_TOP)]
        solid_interior = dolfin.CompiledSubDomain("x[1] > h0 + tol", h0=h0, tol=tol)
        pin = dolfin.DirichletBC(W.sub(1), dolfin.Constant(0.0), solid_interior, "pointwise")
        inlet_p = (dolfin.DirichletBC(W.sub(1), p_in, cm.facets, Ids.INLET)
                   if inlet == "dirichlet-p" else None)
        if mesh_bc == "slip":                 # normal component only: y on the bottom, z at the ends
            zero = dolfin.Constant(0.0)
            fixed = [dolfin.DirichletBC(Vm.sub(1), zero, cm.facets, Ids.BOTTOM)] + [
                dolfin.DirichletBC(Vm.sub(0), zero, cm.facets, i) for i in (Ids.INLET, Ids.OUTLET)]
        else:
            fixed = [dolfin.DirichletBC(Vm, zero2, cm.facets, i)
                     for i in (Ids.BOTTOM, Ids.INLET, Ids.OUTLET)]
        solid_closure = dolfin.CompiledSubDomain("x[1] > h0 - tol", h0=h0, tol=tol)
        solid = dolfin.DirichletBC(Vm, us_target, solid_closure, "pointwise")
        return cls(walls=walls, pressure_pin=pin, inlet_pressure=inlet_p, mesh_fixed=fixed,
                   mesh_solid=solid, p_in=p_in)


def _newton_step(newton, what: str, n: int, t: float, history, **kw) -> int:
    """One Newton solve inside a coupling iteration; a failure becomes the step's SolverError."""
    try:
        return newton.solve(**kw)
    except NewtonError as exc:
        raise SolverError(f"{what} Newton solver failed: {exc}", n, t, history) from None


class FSISolver:
    """Mesh, spaces, time levels, forms, boundary conditions and Newton solvers of one case."""

    def __init__(self, case: Case, numerics: Numerics):
        from alefsi.fem.forms import time_domain_forms
        from alefsi.fem.health import MeshHealth
        from alefsi.fem.mesh import build_mesh
        from alefsi.fem.parallel import Par
        from .schemes import scheme
        import dolfin
        self.case, self.num = case, numerics
        self.fcp = {"quadrature_degree": numerics.quadrature_degree, "optimize": True}
        self.cm = build_mesh(case, numerics)
        self.par = Par(self.cm.mesh.mpi_comm())
        self._spaces()
        self.dt = dolfin.Constant(numerics.dt)
        self.p_in = dolfin.Constant(0.0)
        self.scheme = scheme(numerics.scheme)
        self.a = tuple(dolfin.Constant(c) for c in self.scheme.coefficients(1))
        self.forms = time_domain_forms(self.cm, case, numerics, self.W, self.Vm, self.levels, self.a,
                                       self.dt, self.p_in)
        self.bcs = BoundaryConditions.build(self.cm, case, self.W, self.Vm, self.p_in,
                                            self.us_target, numerics.inlet, numerics.mesh_bc)
        self._check_bcs()
        self.r_scale = self._load_scale()
        self._newtons()
        self.r_floor = self._roundoff_floor()
        self.health = MeshHealth(self.cm, self.Vm, self.par)
        self.sizes = self._sizes()

    # ------------------------------------------------------------------ set-up
    def _spaces(self) -> None:
        import dolfin
        cell = self.cm.mesh.ufl_cell()
        V_el = dolfin.VectorElement("CG", cell, 1)
        Q_el = dolfin.FiniteElement("CG", cell, 1)
        self.W = W = dolfin.FunctionSpace(self.cm.mesh, dolfin.MixedElement([V_el, Q_el]))
        self.Vm = Vm = dolfin.VectorFunctionSpace(self.cm.mesh, "CG", 1)
        # time levels t_{n+1}, t_n, t_{n-1} (alefsi.timedomain.checkpoint.STATE_FIELDS)
        self.vp, self.vp_old, self.vp_old2 = dolfin.Function(W), dolfin.Function(W), dolfin.Function(W)
        self.uhat = dolfin.Function(Vm, name="uhat")
        self.uhat_old, self.uhat_old2 = dolfin.Function(Vm), dolfin.Function(Vm)
        self.levels = {"vp": self.vp, "vp_old": self.vp_old, "vp_old2": self.vp_old2,
                       "uhat": self.uhat, "uhat_old": self.uhat_old, "uhat_old2": self.uhat_old2}
        self.us_target = dolfin.Function(Vm)        # u_s from the scheme (mesh Dirichlet data)
        self.v_m = dolfin.Function(Vm)              # v copied into Vm
        self.to_Vm = dolfin.FunctionAssigner(Vm, W.sub(0))

    def _check_bcs(self) -> None:
        n_pinned = self.par.isum(len(self.bcs.pressure_pin.get_boundary_values()))
        n_solid = self.par.isum(len(self.bcs.mesh_solid.get_boundary_values()))
        if n_pinned == 0 or n_solid == 0:
            raise RuntimeError(f"boundary conditions found no dofs (pressure pin {n_pinned}, "
                               f"solid mesh dofs {n_solid})")

    def _load_scale(self) -> float:
        """The scale of every residual tolerance: the norm of the inlet load vector at p_in = p0."""
        import dolfin
        self.p_in.assign(self.case.p0)
        b = dolfin.assemble(self.forms.inlet_load, form_compiler_parameters=self.fcp)
        self.p_in.assign(0.0)
        scale = float(b.norm("l2"))
        if not scale > 0:
            raise RuntimeError("inlet load vector is zero: inlet facets not found")
        return scale

    def _newtons(self) -> None:
        """Both blocks to newton_rtol (inner_rtol inside coupling iterations when set).

        Fluid-structure: absolute tolerance newton_atol |b_in| (rescaled per step in _couple).
        Mesh motion: its residual has no natural scale (moduli 1: residual ~ displacement), so the
        faithful path converges on the Newton increment, the kept-LU path on the residual, both with
        1e-9 beta h0 per dof (and a 1e-14 round-off floor measured on stiff probes).
        newton_atol_si (the published scripts'): dolfin's test on the residual for both blocks, with
        that absolute tolerance in SI units of each residual (N/m for the fluid-structure rows, m for
        the mesh rows) and, for the kept-LU Newton, the relative test referred to the first residual
        with the Dirichlet mismatch rows, as dolfin's."""
        from .newton import make_newton
        num, case = self.num, self.case
        rtol = num.inner_rtol or num.newton_rtol
        fs_atol = num.newton_atol * self.r_scale
        self.mesh_atol = max(1e-14, 1e-9 * case.beta * case.h0) * math.sqrt(self.Vm.dim())
        mesh_criterion, fs_w, mesh_w = "incremental", None, None
        if num.newton_atol_si is not None:
            units = case.si_units
            fs_atol = num.newton_atol_si / units.residual
            self.mesh_atol = num.newton_atol_si / units.length
            mesh_criterion = "residual"
            # dolfin's relative test as dolfin computes it here (mismatch rows unweighted, scaled
            # units): for the kept-LU Newton the scripts' SI weighting would accept one iteration
            # with old factors and drift 1e-4 from the published answer in 20 steps; this test
            # matches it to 1.5e-6 (docs/published-pipeline.md)
            fs_w = [(bc, 1.0) for bc in self.bcs.fs]
            mesh_w = [(bc, 1.0) for bc in self.bcs.mesh]
        self.fs_newton = make_newton(num, self.forms.R_fs, self.forms.J_fs, self.vp, self.bcs.fs,
                                     self.fcp, rtol=rtol, atol=fs_atol, mismatch_weights=fs_w)
        self.mesh_newton = make_newton(num, self.forms.R_mesh, self.forms.J_mesh, self.uhat,
                                       self.bcs.mesh, self.fcp, rtol=rtol, atol=self.mesh_atol,
                                       criterion=mesh_criterion, mismatch_weights=mesh_w)

    def _roundoff_floor(self) -> float:
        """Residual level Newton can reach on this problem (conditioning-limited round-off).

        Measured once: 3 full Newton iterations for the first step from rest at p_in = p0; the
        state is reset afterwards.  Tolerances below 10x this level would stall (seen on stiff
        solids), so the Newton/coupling absolute floors never go below it."""
        self.p_in.assign(self.case.p0)
        try:
            self.fs_newton.probe(3)
            floor = self.fs_newton.residual()
        finally:
            self.p_in.assign(0.0)                   # back to rest: no load, zero history
            self.vp.vector().zero()
            self.vp_old.vector().zero()
        if not math.isfinite(floor) or floor > 1e-3 * self.r_scale:
            # a floor near the load's own residual would make every step "converge" at once
            raise RuntimeError(f"round-off probe of the fluid-structure Newton solver diverged "
                               f"(residual {floor:.3g} after 3 iterations, load {self.r_scale:.3g}; "
                               f"beta = {self.case.beta:.3g} is beyond what the solver handles)")
        return max(floor, 1e-300)

    def _sizes(self) -> dict:
        import numpy as np
        mesh, par, cells = self.cm.mesh, self.par, self.cm.cells.array()
        sizes = {"cells": par.isum(mesh.num_cells()),
                 "cells_fluid": par.isum(np.sum(cells == Ids.FLUID)),
                 "cells_solid": par.isum(np.sum(cells == Ids.SOLID)),
                 "dofs_fs": self.W.dim(), "dofs_mesh": self.Vm.dim(), "hmin": par.min(mesh.hmin()),
                 "hmax": -par.min(-mesh.hmax()), "mpi_ranks": par.size}
        if par.serial:
            sizes["vertices"] = mesh.num_vertices()
        return sizes

    # ------------------------------------------------------------------ state (checkpoints, retries)
    @property
    def factorizations(self) -> dict:
        """LU factorisations so far (reuse-lu only; the faithful path factorises every iteration)."""
        if self.fs_newton.factorizations is None:
            return {}
        return {"fs": self.fs_newton.factorizations, "mesh": self.mesh_newton.factorizations}

    def set_counters(self, c: dict) -> None:
        if c and self.fs_newton.factorizations is not None:
            self.fs_newton.factorizations = int(c.get("fs", 0))
            self.mesh_newton.factorizations = int(c.get("mesh", 0))

    def get_state(self) -> dict:
        """Copies of every time level (alefsi.timedomain.checkpoint.STATE_FIELDS) as numpy arrays."""
        from .checkpoint import STATE_FIELDS
        return {f: self.levels[f].vector().get_local().copy() for f in STATE_FIELDS}

    def set_state(self, state: dict) -> None:
        import numpy as np
        from .checkpoint import STATE_FIELDS
        for f in STATE_FIELDS:
            vec = self.levels[f].vector()
            vec.set_local(np.asarray(state[f], dtype=float))
            vec.apply("insert")

    def state_sizes(self) -> dict:
        """Global length of each time level (a checkpoint holds the global vectors)."""
        from .checkpoint import STATE_FIELDS
        return {f: self.levels[f].vector().size() for f in STATE_FIELDS}

    def state_ranges(self) -> dict:
        """This rank's (first, last + 1) global index of each time level (serial: the whole)."""
        from .checkpoint import STATE_FIELDS
        return {f: tuple(self.levels[f].vector().local_range()) for f in STATE_FIELDS}

    def state_order(self) -> dict:
        """Per time level, its global dof indices in an order independent of the partition: by the
        mesh's global vertex number, then component (every field is P1).  dolfin's parallel dof
        numbering follows the partition, which is not reproducible between runs, so a checkpoint
        holds each vector in this order and any number of ranks can resume it.  Collective."""
        if getattr(self, "_order", None) is None:
            import numpy as np
            mesh = self.cm.mesh
            gv = np.asarray(mesh.topology().global_indices(0), dtype=np.int64)

            def order(V, leaves):
                dm = V.dofmap()
                r0, r1 = dm.ownership_range()
                l2g = np.asarray(dm.tabulate_local_to_global_dofs(), dtype=np.int64)
                keys, dofs = [], []
                for k, path in enumerate(leaves):
                    S = V
                    for i in path:
                        S = S.sub(i)
                    g = l2g[np.asarray(S.dofmap().entity_dofs(mesh, 0), dtype=np.int64)]
                    own = (g >= r0) & (g < r1)
                    keys.append(gv[own] * len(leaves) + k)
                    dofs.append(g[own])
                keys = self.par.allgather_concat(np.concatenate(keys))
                dofs = self.par.allgather_concat(np.concatenate(dofs))
                if dofs.size != V.dim() or np.unique(keys).size != keys.size:
                    raise RuntimeError("the state's dofs are not one per vertex and component")
                return dofs[np.argsort(keys, kind="stable")]

            w = order(self.W, [(0, 0), (0, 1), (1,)])
            m = order(self.Vm, [(0,), (1,)])
            self._order = {f: (w if f.startswith("vp") else m) for f in self.levels}
        return self._order

    def global_state(self, state: dict):
        """A local state (get_state) as global vectors in state_order on rank 0 (None elsewhere);
        collective."""
        full = self.par.gather_owned(state, self.state_ranges(), self.state_sizes())
        order = self.state_order()
        return None if full is None else {f: v[order[f]] for f, v in full.items()}

    def local_state(self, state: dict) -> dict:
        """This rank's part (for set_state) of global vectors in state_order (global_state's inverse)."""
        import numpy as np
        order, full = self.state_order(), {}
        for f, v in state.items():
            full[f] = np.empty_like(v)
            full[f][order[f]] = v
        return self.par.owned_part(full, self.state_ranges())

    def invalidate(self) -> None:
        """Renew kept LU factors at the next solve (checkpoints, after dt changes)."""
        self.fs_newton.invalidate()
        self.mesh_newton.invalidate()

    def apply_initial_conditions(self) -> None:
        """The Dirichlet values at t = 0 on the first iterate (the published scripts do this; only
        the inlet pressure is not zero, and only the iterate changes, not the state at t = 0)."""
        self.p_in.assign(self.case.p0)
        for bc in self.bcs.fs:
            bc.apply(self.vp.vector())

    def check_state(self, n: int, t: float, history) -> float:
        """NaN/Inf or an inverted element: SolverError at this step; else the smallest det F."""
        return self.health.check(self.vp, self.uhat, self.case.h0, n, t, history)

    def min_det_F(self):
        return self.health.min_det_F(self.uhat)

    # ------------------------------------------------------------------ time steps
    def _set_coefficients(self, coeffs) -> None:
        if any(float(c) != v for c, v in zip(self.a, coeffs)):
            for c, v in zip(self.a, coeffs):
                c.assign(v)
            self.fs_newton.invalidate()            # the Jacobian changed (a0 enters it)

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
        self._set_coefficients(self.scheme.coefficients(n))
        self._shift_history()
        if n > 1 and self.num.mesh_predictor == "extrapolate":
            self._predict_mesh()
        info = self._couple(n, t)
        info["min_det_F"] = self.check_state(n, t, info["history"])
        return info

    def substeps(self, n: int, t: float, m: int) -> dict:
        """Recovery of step n: m backward-Euler sub-steps of dt/m from t - dt to t.

        Afterwards the history levels are those of a regular step (vp_old = state at t - dt), so the
        next regular step of the scheme (BDF2 included) sees uniformly spaced levels."""
        from .schemes import SCHEMES
        dt = self.num.dt
        before = {k: self.levels[k].vector().copy() for k in ("vp", "vp_old", "uhat", "uhat_old")}
        t0 = t - dt
        self.dt.assign(dt / m)
        self._set_coefficients(SCHEMES["be"].a)
        self.invalidate()
        total = {"coupling": 0, "newton_fs": 0, "newton_mesh": 0, "history": [], "substeps": m,
                 "min_det_F": float("inf")}
        try:
            for j in range(1, m + 1):
                tj = t0 + j * dt / m
                self.p_in.assign(self.case.p0 * math.cos(tj))
                self._shift_history()
                if j > 1 and self.num.mesh_predictor == "extrapolate":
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
        for level, prev in (("vp_old", "vp"), ("vp_old2", "vp_old"), ("uhat_old", "uhat"),
                            ("uhat_old2", "uhat_old")):
            f = self.levels[level].vector()
            f.zero()
            f.axpy(1.0, before[prev])
        return total

    def update_solid_target(self) -> None:
        """uhat = u_s on the solid (eq:ale_fsi_coupling_u), u_s from alefsi.timedomain.schemes.solid_displacement."""
        from .schemes import solid_displacement
        if self.num.solid_target == "project":           # the published scripts' L2 projection
            self._project_solid_target()
            return
        self.to_Vm.assign(self.v_m, self.vp.sub(0))
        a = tuple(float(c) for c in self.a)
        us = solid_displacement(a, float(self.dt), self.v_m.vector().get_local(),
                                self.uhat_old.vector().get_local(),
                                self.uhat_old2.vector().get_local())
        self.us_target.vector().set_local(us)
        self.us_target.vector().apply("insert")

    def _project_solid_target(self) -> None:
        import dolfin
        from .schemes import solid_displacement
        import ufl
        v, _ = ufl.split(self.vp)
        u_s = solid_displacement(self.a, self.dt, v, self.uhat_old, self.uhat_old2)
        self.us_target.assign(dolfin.project(u_s, self.Vm))

    def coupling_norm(self) -> float:
        """The residual the coupling test uses: Dirichlet rows removed ("interior"), or the published
        scripts' (the rows hold the mismatch x - g, in their SI weighting)."""
        if self.num.coupling_test == "interior":
            return self.fs_newton.residual()
        from .newton import mismatch_norm
        r_free = self.fs_newton.residual()            # Dirichlet rows zeroed, x unchanged
        return math.hypot(r_free, mismatch_norm(self.bcs.fs_weights(self.case.si_units),
                                                self.vp.vector()))

    def _couple(self, n: int, t: float) -> dict:
        """Quasi-direct coupling iterations at the current p_in, dt and scheme coefficients."""
        num = self.num
        # the fluid-structure solver's own residual evaluation serves the coupling test and, for the
        # kept-LU solver, the next Newton start (one assembly fewer per coupling iteration); with a
        # Dirichlet inlet pressure the iterate changes when the conditions are applied: no sharing
        share = num.inlet == "neumann" and num.coupling_test == "interior"
        r0 = self.coupling_norm()
        history = [r0]
        if not math.isfinite(r0):
            raise SolverError("fluid-structure residual is not finite at the start of the step", n, t,
                              history)
        # Newton absolute tolerance scaled to this step's residual: later coupling iterations start
        # close to convergence, where a relative test alone would stall at round-off.
        if num.newton_atol_si is None:
            self.fs_newton.atol = max(num.newton_atol * self.r_scale, num.newton_rtol * r0,
                                      10.0 * self.r_floor)
        else:                         # the published fixed tolerance, above the round-off level
            self.fs_newton.atol = max(num.newton_atol_si / self.case.si_units.residual,
                                      10.0 * self.r_floor)
        floor = max(num.coupling_atol * self.r_scale, 10.0 * self.r_floor)
        newton_fs = newton_mesh = 0
        for k in range(1, num.coupling_max_iter + 1):
            newton_fs += _newton_step(self.fs_newton, "fluid-structure", n, t, history,
                                      residual_current=share)
            self.update_solid_target()
            newton_mesh += _newton_step(self.mesh_newton, "mesh-motion", n, t, history)
            r = self.coupling_norm()
            history.append(r)
            if not math.isfinite(r):
                raise SolverError("fluid-structure residual is not finite", n, t, history)
            if r <= num.coupling_rtol * r0 or r <= floor:
                return {"coupling": k, "newton_fs": newton_fs, "newton_mesh": newton_mesh,
                        "history": history}
        raise SolverError(f"coupling did not converge in {num.coupling_max_iter} iterations "
                          f"(rtol {num.coupling_rtol:g}, floor {floor:.3e})", n, t, history)
