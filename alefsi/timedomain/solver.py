"""Quasi-direct ALE-FSI solver of one case (paper Sec. "Implementation in FEniCS").

Per step: (i) fluid-structure Newton for (v, p) with the mesh held fixed, (ii) the solid
displacement u_s as Dirichlet data of the mesh, (iii) Newton for the mesh motion uhat, repeated until
the assembled fluid-structure residual (BC rows removed, l2 norm) drops below coupling_rtol times
its value at the start of the step (or below an absolute floor scaled by the inlet load).  Failures
raise `SolverError`; nothing falls through silently.

`FSISolver` builds the quasi-direct layout on the channel problem (alefsi.fem.channel: spaces, named
boundary conditions), the time levels (alefsi.timedomain.levels), the forms and the two Newton
solvers (alefsi.timedomain.newton), and advances one step.  The run -- time loop, recovery,
checkpoints, outputs -- is alefsi.timedomain.loop.
"""
from __future__ import annotations

import math

from alefsi.config.case import Case
from alefsi.config.numerics import Numerics
from alefsi.errors import InputError, NewtonError, SolverError
from alefsi.fem.channel import ChannelProblem
from alefsi.fem.health import MeshHealth
from alefsi.fem.meshmap import AlgebraicMeshMap

from .levels import TimeLevels
from .newton import FlowBorder, make_newton, mismatch_norm
from .relax import Aitken
from .residual import time_domain_forms
from .schemes import SCHEMES, solid_displacement

__all__ = ["FSISolver", "PROBE_SMALL_LOAD"]

PROBE_SMALL_LOAD = 1e-3     # the round-off probe's load where the full one is too large a jump


def _newton_step(newton, what: str, n: int, t: float, history, **kw) -> int:
    """One Newton solve inside a coupling iteration; a failure becomes the step's SolverError."""
    try:
        return newton.solve(**kw)
    except NewtonError as exc:
        raise SolverError(f"{what} Newton solver failed: {exc}", n, t, history) from None


class FSISolver:
    """Spaces, time levels, forms, boundary conditions and Newton solvers of one case."""

    def __init__(self, case: Case, numerics: Numerics, channel: ChannelProblem = None, comm=None):
        import dolfin
        self.case, self.num = case, numerics
        self.fcp = {"quadrature_degree": numerics.quadrature_degree, "optimize": True}
        self.channel = ch = ChannelProblem(case, numerics, comm=comm) if channel is None else channel
        self.cm, self.par = ch.cm, ch.par
        self.W, self.Vm, self.layout = ch.quasi_direct()
        self.levels = TimeLevels(self.W, self.Vm, self.cm.mesh, self.par)
        self.vp, self.uhat = self.levels.vp, self.levels.uhat
        self.us_target = dolfin.Function(self.Vm)        # u_s from the scheme (mesh Dirichlet data)
        self.v_m = dolfin.Function(self.Vm)              # v copied into Vm
        self.to_Vm = dolfin.FunctionAssigner(self.Vm, self.W.sub(0))
        self.dt = dolfin.Constant(numerics.dt)
        self.ramp_cycles = numerics.ramp(case.beta)
        self.p_in = dolfin.Constant(0.0)
        self.scheme = SCHEMES[numerics.scheme]
        self.a = tuple(dolfin.Constant(c) for c in self.scheme.coefficients(1))
        self.forms = time_domain_forms(self.cm, case, numerics, self.W, self.Vm, self.levels.functions,
                                       self.a, self.dt, self.p_in)
        self.bcs = ch.conditions(self.layout, self.p_in, self.us_target)
        ch.check_conditions(self.bcs)
        self.r_scale = ch.load_scale(self.forms.inlet_load, self.p_in, self.fcp)
        self._newtons()
        self.r_floor = self._roundoff_floor()
        self.mesh_map = self._mesh_map()
        self.relax = (Aitken(list(self.bcs.mesh_solid.get_boundary_values().keys()))
                      if numerics.coupling_relax_for(case.beta) == "aitken" else None)
        self.health = MeshHealth(self.cm, self.Vm, self.par)
        self.sizes = ch.sizes(("fluid_structure", self.W), ("mesh", self.Vm))

    # ------------------------------------------------------------------ set-up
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
        # flow-rate control (Appendix B): p_in is one more unknown of the fluid-structure Newton
        self.border = (FlowBorder(self.p_in, self.forms.inlet_unit, self.forms.inflow, self.fcp,
                                  abs(case.q0)) if case.control == "flow" else None)
        self.fs_newton = make_newton(num, self.forms.R_fs, self.forms.J_fs, self.vp, self.bcs.fs,
                                     self.fcp, rtol=rtol, atol=fs_atol, mismatch_weights=fs_w,
                                     border=self.border)
        self.mesh_newton = make_newton(num, self.forms.R_mesh, self.forms.J_mesh, self.uhat,
                                       self.bcs.mesh, self.fcp, rtol=rtol, atol=self.mesh_atol,
                                       criterion=mesh_criterion, mismatch_weights=mesh_w)

    def _mesh_map(self):
        """The algebraic mesh map (Numerics.mesh_motion_for: alefsi.fem.meshmap), None for the
        elastic mesh (its Newton solve)."""
        if self.num.mesh_motion_for(self.case.beta, self.par.serial) != "algebraic":
            return None
        if not self.par.serial:
            raise InputError("mesh_motion algebraic runs serially: use --mesh-motion elastic (or "
                             "auto) under MPI")
        return AlgebraicMeshMap(self.Vm, self.case.h0, self.channel.tol)

    def _probe(self, s: float) -> float:
        """The residual 3 Newton iterations reach for the first step from rest at p_in = s p0 (the
        state is reset afterwards)."""
        self.p_in.assign(s * self.case.p0)
        border, self.fs_newton.border = self.fs_newton.border, None     # the plain Newton here
        try:
            self.fs_newton.probe(3)
            return self.fs_newton.residual()
        finally:
            self.fs_newton.border = border
            self.p_in.assign(0.0)                   # back to rest: no load, zero history
            self.levels.vp.vector().zero()
            self.levels.vp_old.vector().zero()

    def _roundoff_floor(self) -> float:
        """Residual level Newton can reach on this problem (conditioning-limited round-off).

        Measured: 3 Newton iterations for the first step from rest at p_in = p0, and at p_in = s p0
        (s = PROBE_SMALL_LOAD, where the problem is linear and Newton reaches round-off at once),
        the latter scaled by 1/s (round-off is proportional to the state's size).  The full-load
        level is the floor when it is within 10x of the scaled small-load one (it reached round-off);
        otherwise the jump from rest was too large for 3 iterations (large beta: the "floor" would
        be an unconverged residual and every step would stop there) and the scaled small-load level
        is the floor.  Tolerances below 10x the floor would stall (seen on stiff solids), so the
        Newton/coupling absolute floors never go below it."""
        s = PROBE_SMALL_LOAD
        counted = self.fs_newton.factorizations
        small = self._probe(s)             # first: the full-load probe's factors are the ones kept
        self.fs_newton.factorizations = counted      # (and its count), as before this probe existed
        full = self._probe(1.0)
        if not (math.isfinite(small) and small <= 1e-6 * self.r_scale):
            # not at round-off even where the problem is linear: the solver cannot handle this case
            raise NewtonError(f"round-off probe of the fluid-structure Newton solver diverged "
                              f"(residual {small:.3g} after 3 iterations at {s:g} of the load "
                              f"{self.r_scale:.3g}; {full:.3g} at the full load)")
        self.probe_load = 1.0 if (math.isfinite(full) and full <= 10.0 * small / s) else s
        return max(full if self.probe_load == 1.0 else small / s, 1e-300)

    # ------------------------------------------------------------------ Newton counters, kept factors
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

    def load_factor(self, t: float) -> float:
        """The ramp r(t) of the inlet amplitude: (1 - cos(pi t/t_r))/2 for t < t_r = 2 pi x the ramp's
        cycles (Numerics.ramp), 1 afterwards: a start from rest without a load jump, smooth in t."""
        t_r = 2 * math.pi * self.ramp_cycles
        return 1.0 if t >= t_r else 0.5 * (1.0 - math.cos(math.pi * t / t_r))

    def set_inlet(self, t: float) -> None:
        """The inlet condition at time t: p_in = r(t) p0 cos t (pressure control), or the inflow
        target r(t) q0 cos t with p_in the Newton's unknown, started from its last value (flow
        control); r the ramp (load_factor)."""
        r = self.load_factor(t)
        if self.border is None:
            self.p_in.assign(r * self.case.p0 * math.cos(t))
        else:
            self.border.target = r * self.case.q0 * math.cos(t)

    def step(self, n: int, t: float) -> dict:
        """Advance from t - dt to t; returns iteration counts, the residual history and min det F."""
        self.set_inlet(t)
        self._set_coefficients(self.scheme.coefficients(n))
        self.levels.shift()
        if n > 1 and self.num.mesh_predictor == "extrapolate":
            self.levels.extrapolate_mesh()
        info = self._couple(n, t)
        info["min_det_F"] = self.check_state(n, t, info["history"])
        return info

    def substeps(self, n: int, t: float, m: int) -> dict:
        """Recovery of step n: m backward-Euler sub-steps of dt/m from t - dt to t.

        Afterwards the history levels are those of a regular step (vp_old = state at t - dt), so the
        next regular step of the scheme (BDF2 included) sees uniformly spaced levels."""
        dt = self.num.dt
        before = self.levels.copies(("vp", "vp_old", "uhat", "uhat_old"))
        t0 = t - dt
        self.dt.assign(dt / m)
        self._set_coefficients(SCHEMES["be"].a)
        self.invalidate()
        total = {"coupling": 0, "newton_fs": 0, "newton_mesh": 0, "history": [], "substeps": m,
                 "min_det_F": float("inf")}
        try:
            for j in range(1, m + 1):
                tj = t0 + j * dt / m
                self.set_inlet(tj)
                self.levels.shift()
                if j > 1 and self.num.mesh_predictor == "extrapolate":
                    self.levels.extrapolate_mesh()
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
            self.levels.put(level, before[prev])
        return total

    def update_solid_target(self) -> None:
        """uhat = u_s on the solid (eq:ale_fsi_coupling_u), u_s from alefsi.timedomain.schemes.solid_displacement."""
        if self.num.solid_target == "project":           # the published scripts' L2 projection
            self._project_solid_target()
            return
        self.to_Vm.assign(self.v_m, self.vp.sub(0))
        a = tuple(float(c) for c in self.a)
        us = solid_displacement(a, float(self.dt), self.v_m.vector().get_local(),
                                self.levels.uhat_old.vector().get_local(),
                                self.levels.uhat_old2.vector().get_local())
        self.us_target.vector().set_local(us)
        self.us_target.vector().apply("insert")

    def _project_solid_target(self) -> None:
        import dolfin
        import ufl
        v = ufl.split(self.vp)[0]
        u_s = solid_displacement(self.a, self.dt, v, self.levels.uhat_old, self.levels.uhat_old2)
        self.us_target.assign(dolfin.project(u_s, self.Vm))

    def coupling_norm(self) -> float:
        """The residual the coupling test uses: Dirichlet rows removed ("interior"), or the published
        scripts' (the rows hold the mismatch x - g, in their SI weighting)."""
        if self.num.coupling_test == "interior":
            return self.fs_newton.residual()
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
        if self.relax is not None:
            self.relax.reset()
        for k in range(1, num.coupling_max_iter + 1):
            newton_fs += _newton_step(self.fs_newton, "fluid-structure", n, t, history,
                                      residual_current=share)
            self.update_solid_target()
            if self.relax is not None:
                self.relax.relax(self.us_target, self.uhat)
            if self.mesh_map is None:
                newton_mesh += _newton_step(self.mesh_newton, "mesh-motion", n, t, history)
            else:                                   # uhat = A u_s: no Newton
                self.mesh_map.apply(self.us_target, self.uhat, self.bcs.mesh_fixed)
            r = self.coupling_norm()
            history.append(r)
            if not math.isfinite(r):
                raise SolverError("fluid-structure residual is not finite", n, t, history)
            if r <= num.coupling_rtol * r0 or r <= floor:
                return {"coupling": k, "newton_fs": newton_fs, "newton_mesh": newton_mesh,
                        "history": history}
        raise SolverError(f"coupling did not converge in {num.coupling_max_iter} iterations "
                          f"(rtol {num.coupling_rtol:g}, floor {floor:.3e})", n, t, history)
