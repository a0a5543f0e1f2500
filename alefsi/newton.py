"""Newton economy: a Newton solver that keeps its LU factorisation across iterations and steps.

The fluid-structure nonlinearity is O(beta) ~ 3e-3, so the Jacobian changes little within a step
and from one step to the next.  `ReusedLUNewton` is modified Newton with the EXACT residual: it
factorises J once, reuses the factors while the residual contracts fast enough, and refactorises
(assembling J at the current iterate) when the contraction ratio |r_k|/|r_{k-1}| exceeds
`refactor_ratio`, when the factors are older than `max_age` solves, or on request (e.g. when dt
changes).  The converged answer is the root of the same residual as with full Newton; only the path
differs.  Failure (non-finite residual, no convergence in max_iter) raises NewtonError.

Same interface as dolfin's NonlinearVariationalSolver where the time loop needs it: `solve()`
returns (iterations, converged).
"""
from __future__ import annotations

import math

__all__ = ["NewtonError", "ReusedLUNewton", "LU_METHODS"]

LU_METHODS = ("mumps", "umfpack", "superlu", "petsc", "default")


class NewtonError(RuntimeError):
    def __init__(self, msg, history):
        self.history = list(history)
        super().__init__(f"{msg}; residual history [{', '.join(f'{r:.3e}' for r in self.history)}]")


class ReusedLUNewton:
    """Modified Newton with a kept LU factorisation for F(u) = 0 with Dirichlet conditions `bcs`."""

    def __init__(self, F, J, u, bcs, *, form_compiler_parameters=None, lu_method="mumps",
                 rtol=1e-8, atol=1e-10, max_iter=25, refactor_ratio=0.3, max_age=None):
        import dolfin
        if lu_method not in LU_METHODS:
            raise ValueError(f"lu_method must be one of {LU_METHODS} (got {lu_method!r})")
        self.F, self.J, self.u = F, J, u
        self.bcs = list(bcs)
        self.bcs_hom = []
        for bc in self.bcs:
            h = dolfin.DirichletBC(bc)
            h.homogenize()
            self.bcs_hom.append(h)
        self.fcp = form_compiler_parameters or {}
        # compiled once: dolfin.assemble(ufl_form) would re-wrap (and look up the JIT cache) per call
        self.F_form = dolfin.Form(F, form_compiler_parameters=self.fcp)
        self.J_form = dolfin.Form(J, form_compiler_parameters=self.fcp)
        # Dirichlet rows, found once (pointwise conditions search the mesh on every apply); the
        # homogeneous conditions on residuals are then a cheap indexed assignment
        import numpy as np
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
        self.refactor_ratio, self.max_age = refactor_ratio, max_age
        self.A = dolfin.PETScMatrix()
        self.b = dolfin.PETScVector()
        self.du = dolfin.PETScVector()
        self.lu = dolfin.PETScLUSolver(u.function_space().mesh().mpi_comm(), lu_method)
        self.fresh = False          # factors exist
        self.age = 0                # solves since the last factorisation
        self.n_factorizations = 0
        self.n_iterations = 0

    def invalidate(self) -> None:
        """Force a new factorisation at the next solve (e.g. after changing dt)."""
        self.fresh = False

    def _factor(self) -> None:
        import dolfin
        # keep_diagonal: blocks posed on part of the domain (mesh motion on the fluid only) have
        # rows that only the Dirichlet conditions fill
        dolfin.assemble(self.J_form, tensor=self.A, keep_diagonal=True)
        for bc in self.bcs_hom:
            bc.apply(self.A)
        self.lu.set_operator(self.A)
        self.fresh, self.age = True, 0
        self.n_factorizations += 1

    def residual(self) -> float:
        """Assemble F at the current iterate (Dirichlet rows zeroed) and return its l2 norm."""
        import dolfin
        dolfin.assemble(self.F_form, tensor=self.b)
        if len(self.bc_rows):
            self.b[self.bc_rows] = 0.0
        self._r_current = float(self.b.norm("l2"))
        return self._r_current

    def solve(self, residual_current: bool = False):
        """Newton to |F| <= max(atol, rtol |F_0|).  residual_current=True: the caller guarantees that
        the last `residual()` call was made at the current iterate, which already satisfies the
        Dirichlet conditions (saves one assembly)."""
        x = self.u.vector()
        if residual_current and getattr(self, "_r_current", None) is not None:
            r = self._r_current
        else:
            for bc in self.bcs:
                bc.apply(x)
            r = self.residual()
        history = [r]
        if not math.isfinite(r):
            raise NewtonError("residual is not finite", history)
        tol = max(self.atol, self.rtol * r)
        if r <= tol:
            return 0, True
        prev = r
        for k in range(1, self.max_iter + 1):
            if not self.fresh or (self.max_age is not None and self.age >= self.max_age):
                self._factor()
            self.lu.solve(self.du, self.b)
            self.age += 1
            x.axpy(-1.0, self.du)
            r = self.residual()
            history.append(r)
            self.n_iterations += 1
            if not math.isfinite(r):
                raise NewtonError("residual is not finite", history)
            if r <= tol:
                return k, True
            if r > self.refactor_ratio * prev:
                self.fresh = False             # slow contraction: new Jacobian next iteration
            prev = r
        raise NewtonError(f"no convergence in {self.max_iter} iterations (tol {tol:.3e})", history)
