"""One Newton interface, two implementations.

`Newton` solves F(u) = 0 for a dolfin Function u with Dirichlet conditions `bcs`:

    solve(residual_current=False) -> iterations   to |F| <= max(atol, rtol |F_0|); NewtonError else
    residual() -> float         l2 norm of F at the current iterate, Dirichlet rows zeroed
    probe(iterations)           that many full Newton iterations whatever the tolerances (the
                                round-off level of the residual; never raises on non-convergence)
    atol                        absolute tolerance (settable: the coupling scales it per step)
    invalidate()                new Jacobian factors at the next solve (after dt changes)
    factorizations              LU factorisations so far (None when every iteration factorises)

`DolfinNewton` is dolfin's NonlinearVariationalSolver (the paper's and the published scripts'
solver: a new LU factorisation every iteration).  `ReusedLUNewton` is modified Newton with the EXACT
residual: the fluid-structure nonlinearity is O(beta) ~ 3e-3, so the Jacobian changes little within
a step and from one step to the next; it factorises J once, reuses the factors while the residual
contracts fast enough and refactorises (assembling J at the current iterate) when the contraction
ratio |r_k|/|r_{k-1}| exceeds `refactor_ratio`, or on request.  The converged answer is the root of
the same residual as with full Newton; only the path differs.  `make_newton` picks one from Numerics.
"""
from __future__ import annotations

import math

import numpy as np

from alefsi.errors import NewtonError

__all__ = ["Newton", "DolfinNewton", "ReusedLUNewton", "make_newton", "NewtonError",
           "mismatch_norm", "FlowBorder"]


def mismatch_norm(weights, x) -> float:
    """sqrt(sum over (bc, w) of w^2 |x - g|^2 on the rows of bc): the Dirichlet rows of a residual
    assembled at an iterate x that does not satisfy the conditions yet (what dolfin's assembler puts
    there), each block weighted (the published scripts' norm in SI units mixes Pa and N/m)."""
    total = 0.0
    for bc, w in weights:
        tmp = x.copy()
        tmp.zero()
        bc.apply(tmp, x)                  # rows of bc: x - g; the others stay 0
        total += (w * float(tmp.norm("l2"))) ** 2
    return math.sqrt(total)


class FlowBorder:
    """Flow-rate control in a Newton solve (paper Appendix B): the inlet pressure p_in is one more
    unknown and the inflow its equation, c . x = q (c the inflow functional int_inlet v.(-n_y) of the
    state x, q the target: q0 cos t at the step's time).  With g = dF/dp_in (the inlet load per
    unit p_in at the current mesh) the bordered Newton system
        [J  g] [dx]     [F        ]
        [c' 0] [ds] = - [c . x - q]
    is solved with the factors of J: J du = F, J y = g, ds = (c . x - q - c . du)/(c . y),
    dx = -du - ds y; after every iteration c . x = q exactly (the constraint is linear), whatever J's
    accuracy (kept factors)."""

    def __init__(self, p_in, unit_load, inflow, fcp, q_scale: float):
        import dolfin
        self.p_in = p_in
        self.unit_load = dolfin.Form(unit_load, form_compiler_parameters=fcp)
        self.c = dolfin.assemble(dolfin.Form(inflow, form_compiler_parameters=fcp))
        self.target = 0.0
        self.tol = 1e-12 * q_scale      # the constraint holds to round-off after one iteration

    def mismatch(self, x) -> float:
        return float(self.c.inner(x)) - self.target

    def holds(self, x) -> bool:
        return abs(self.mismatch(x)) <= self.tol


class Newton:
    """The interface (see the module docstring); subclasses implement it."""
    atol: float
    factorizations = None
    border = None              # FlowBorder (flow-rate control), ReusedLUNewton only

    def __init__(self, F, J, u, bcs, fcp):
        import dolfin
        self.F, self.J, self.u, self.fcp = F, J, u, dict(fcp or {})
        self.bcs = list(bcs)
        self.bcs_hom = []
        for bc in self.bcs:
            h = dolfin.DirichletBC(bc)
            h.homogenize()
            self.bcs_hom.append(h)
        self.comm = u.function_space().mesh().mpi_comm()     # the run's (MPI.comm_self for a case
        self.b = dolfin.PETScVector(self.comm)                # of its own: PETSc's default is world)
        # compiled once: dolfin.assemble(ufl_form) would re-wrap (and look up the JIT cache) per call
        self.F_form = dolfin.Form(F, form_compiler_parameters=self.fcp)

    def residual(self) -> float:
        import dolfin
        dolfin.assemble(self.F_form, tensor=self.b)
        self._zero_bc_rows(self.b)
        return float(self.b.norm("l2"))

    def _zero_bc_rows(self, b) -> None:
        for bc in self.bcs_hom:
            bc.apply(b)

    def solve(self, residual_current: bool = False) -> int:
        raise NotImplementedError

    def probe(self, iterations: int) -> None:
        raise NotImplementedError

    def invalidate(self) -> None:
        """Nothing kept between solves."""


class DolfinNewton(Newton):
    """dolfin's NonlinearVariationalSolver; criterion "residual" (dolfin's default) or "incremental"
    (|du_k| <= rtol |du_0| or <= atol)."""

    def __init__(self, F, J, u, bcs, fcp, *, rtol, atol, max_iter, linear_solver="default",
                 criterion="residual"):
        import dolfin
        super().__init__(F, J, u, bcs, fcp)
        problem = dolfin.NonlinearVariationalProblem(F, u, self.bcs, J, form_compiler_parameters=self.fcp)
        self.solver = dolfin.NonlinearVariationalSolver(problem)
        self.prm = prm = self.solver.parameters["newton_solver"]
        prm["relative_tolerance"] = rtol
        prm["absolute_tolerance"] = atol
        prm["maximum_iterations"] = max_iter
        prm["error_on_nonconvergence"] = True
        prm["linear_solver"] = linear_solver
        prm["convergence_criterion"] = criterion
        prm["report"] = False

    @property
    def atol(self) -> float:
        return self.prm["absolute_tolerance"]

    @atol.setter
    def atol(self, value: float) -> None:
        self.prm["absolute_tolerance"] = value

    def solve(self, residual_current: bool = False) -> int:
        """dolfin assembles its own residual: `residual_current` is accepted and ignored."""
        try:
            its, converged = self.solver.solve()
        except RuntimeError as exc:
            lines = str(exc).strip().splitlines()
            reason = next((ln for ln in lines if "Reason" in ln), lines[-1] if lines else "")
            raise NewtonError(reason.strip()) from None
        if not converged:
            raise NewtonError("did not converge")
        return int(its)

    def probe(self, iterations: int) -> None:
        import dolfin
        prm = self.prm
        keys = ("absolute_tolerance", "relative_tolerance", "maximum_iterations",
                "error_on_nonconvergence")
        saved = {k: prm[k] for k in keys}
        prm["absolute_tolerance"], prm["relative_tolerance"] = 1e-300, 1e-300
        prm["maximum_iterations"], prm["error_on_nonconvergence"] = iterations, False
        level = dolfin.get_log_level()
        dolfin.set_log_level(dolfin.LogLevel.ERROR)      # the probe stops at max iterations on purpose
        try:
            self.solver.solve()
        finally:
            for k in keys:
                prm[k] = saved[k]
            dolfin.set_log_level(dolfin.LogLevel(level) if isinstance(level, int) else level)


class ReusedLUNewton(Newton):
    """Modified Newton with a kept LU factorisation (see the module docstring)."""

    def __init__(self, F, J, u, bcs, fcp=None, *, lu_method="mumps", rtol=1e-8, atol=1e-10,
                 max_iter=25, refactor_ratio=0.3, mismatch_weights=None, border: FlowBorder = None):
        import dolfin
        super().__init__(F, J, u, bcs, fcp)
        self.border = border           # flow-rate control: p_in one more unknown (FlowBorder)
        self.J_form = dolfin.Form(J, form_compiler_parameters=self.fcp)
        # Dirichlet rows, found once (pointwise conditions search the mesh on every apply); the
        # homogeneous conditions on residuals are then a cheap indexed assignment
        rows = [np.fromiter(bc.get_boundary_values().keys(), dtype=np.intc) for bc in self.bcs]
        self.bc_rows = np.unique(np.concatenate(rows)) if rows else np.zeros(0, dtype=np.intc)
        if dolfin.MPI.size(u.function_space().mesh().mpi_comm()) > 1:
            # under MPI a rank's boundary values may miss owned dofs of facets held by another rank;
            # bc.apply gathers them: the rows it zeroes in a vector of ones (owned, local indexing)
            ones = dolfin.Function(u.function_space()).vector()
            ones[:] = 1.0
            for bc in self.bcs_hom:
                bc.apply(ones)
            self.bc_rows = np.nonzero(ones.get_local() == 0.0)[0].astype(np.intc)
        self.rtol, self.atol, self.max_iter = rtol, atol, max_iter
        self.refactor_ratio = refactor_ratio
        # dolfin's convergence test (the published scripts'): relative to the first residual of the
        # solve taken BEFORE the Dirichlet values are set (their rows hold x - g, weighted)
        self.mismatch_weights = list(mismatch_weights) if mismatch_weights is not None else None
        self.A = dolfin.PETScMatrix(self.comm)
        self.du = dolfin.PETScVector(self.comm)
        self.lu = dolfin.PETScLUSolver(self.comm, lu_method)
        self.fresh = False          # factors exist
        self.factorizations = 0
        self.n_iterations = 0
        self._r_current = None

    def invalidate(self) -> None:
        self.fresh = False

    def _factor(self) -> None:
        import dolfin
        # keep_diagonal: blocks posed on part of the domain (mesh motion on the fluid only) have
        # rows that only the Dirichlet conditions fill
        dolfin.assemble(self.J_form, tensor=self.A, keep_diagonal=True)
        for bc in self.bcs_hom:
            bc.apply(self.A)
        self.lu.set_operator(self.A)
        self.fresh = True
        self.factorizations += 1
        self.y = None                         # J^-1 g of these factors, when a border asks for it

    def _solve_linear(self, out, rhs) -> None:
        """out = J^-1 rhs with the kept factors; a failed factorisation (a singular or non-finite
        Jacobian) is a NewtonError, as a diverged iteration."""
        try:
            self.lu.solve(out, rhs)
        except RuntimeError as exc:
            lines = [ln for ln in str(exc).splitlines() if "Reason" in ln]
            raise NewtonError(f"the linear solve failed ({lines[0].strip() if lines else exc})") from None

    def _step(self, x, border) -> None:
        """x <- x - J^-1 F (the bordered step with a FlowBorder) with the kept factors."""
        self._solve_linear(self.du, self.b)
        if border is None:
            x.axpy(-1.0, self.du)
        else:
            y = self._bordering()
            ds = (border.mismatch(x) - float(border.c.inner(self.du))) / float(border.c.inner(y))
            x.axpy(-1.0, self.du)
            x.axpy(-ds, y)
            border.p_in.assign(float(border.p_in) + ds)

    def _bordering(self):
        """y = J^-1 g with the current factors (FlowBorder; once per factorisation)."""
        import dolfin
        if getattr(self, "y", None) is None:
            g = dolfin.assemble(self.border.unit_load)
            self._zero_bc_rows(g)
            self.y = dolfin.PETScVector(self.comm)
            self._solve_linear(self.y, g)
        return self.y

    def _zero_bc_rows(self, b) -> None:
        if len(self.bc_rows):
            b[self.bc_rows] = 0.0

    def residual(self) -> float:
        self._r_current = super().residual()
        return self._r_current

    def _start(self, residual_current: bool):
        """(r, r_ref): the residual at the iterate with the Dirichlet values set, and the residual the
        relative test refers to (r itself, or dolfin's: with the mismatch rows, before they are set)."""
        if residual_current and self._r_current is not None:
            return self._r_current, self._r_current
        x = self.u.vector()
        r_ref = None
        if self.mismatch_weights is not None:
            r_free = super().residual()            # free rows at x as it is
            r_ref = math.hypot(r_free, mismatch_norm(self.mismatch_weights, x))
        for bc in self.bcs:
            bc.apply(x)
        r = self.residual()
        return r, (r if r_ref is None else r_ref)

    def _iterate(self, r: float, tol: float, max_iter: int, refactor_always: bool,
                 tol0: float = None) -> int:
        """Newton iterations from residual norm r until |F| <= tol (before the first iteration:
        <= tol0, default tol); NewtonError after max_iter."""
        x, border = self.u.vector(), self.border
        history = [r]
        if not math.isfinite(r):
            raise NewtonError("residual is not finite", history)
        if r <= (tol if tol0 is None else tol0) and (border is None or border.holds(x)):
            return 0
        prev = r
        for k in range(1, max_iter + 1):
            if refactor_always or not self.fresh:
                self._factor()
            self._step(x, border)
            r = self.residual()
            history.append(r)
            self.n_iterations += 1
            if not math.isfinite(r):
                raise NewtonError("residual is not finite", history)
            if r <= tol:
                return k
            if r > self.refactor_ratio * prev:
                self.fresh = False             # slow contraction: new Jacobian next iteration
            prev = r
        raise NewtonError(f"no convergence in {max_iter} iterations (tol {tol:.3e})", history)

    def solve(self, residual_current: bool = False) -> int:
        """residual_current=True: the caller guarantees that the last `residual()` call was made at
        the current iterate, which already satisfies the Dirichlet conditions (saves one assembly).
        With mismatch_weights, dolfin's test: converged before any iteration iff r_ref <= atol (the
        relative residual is 1 there), then |F| <= max(atol, rtol r_ref)."""
        r, r_ref = self._start(residual_current)
        tol = max(self.atol, self.rtol * r_ref)
        tol0 = None
        if self.mismatch_weights is not None:
            tol0 = math.inf if r_ref <= self.atol else -1.0
        return self._iterate(r, tol, self.max_iter, refactor_always=False, tol0=tol0)

    def probe(self, iterations: int) -> None:
        """The level this solver reaches: one factorisation, then kept-factor iterations until the
        residual stops halving (round-off), at most 3 * iterations; the factors are kept.  (A new
        factorisation per iteration gives the same level at 3 factorisations: ~30 s at 2e5 cells.)"""
        x = self.u.vector()
        r = self._start(False)[0]
        self._factor()
        for _ in range(3 * iterations):
            if not math.isfinite(r):
                return                    # the caller checks the residual
            self._solve_linear(self.du, self.b)
            x.axpy(-1.0, self.du)
            r_new = self.residual()
            self.n_iterations += 1
            if not r_new < 0.5 * r:
                return
            r = r_new


def make_newton(numerics, F, J, u, bcs, fcp, *, rtol, atol, criterion="residual",
                mismatch_weights=None, border: FlowBorder = None) -> Newton:
    """The Newton of `numerics.newton`: "faithful" (DolfinNewton) or "reuse-lu" (ReusedLUNewton;
    it always tests the residual, whatever `criterion`; mismatch_weights: dolfin's relative test,
    see ReusedLUNewton; border: flow-rate control, reuse-lu only)."""
    if numerics.newton == "reuse-lu":
        return ReusedLUNewton(F, J, u, bcs, fcp, lu_method=numerics.lu_method, rtol=rtol, atol=atol,
                              max_iter=numerics.newton_max_iter,
                              refactor_ratio=numerics.refactor_ratio,
                              mismatch_weights=mismatch_weights, border=border)
    if border is not None:
        raise ValueError("flow-rate control needs the kept-LU Newton (numerics.newton='reuse-lu')")
    return DolfinNewton(F, J, u, bcs, fcp, rtol=rtol, atol=atol, max_iter=numerics.newton_max_iter,
                        linear_solver=numerics.linear_solver, criterion=criterion)
