"""The O(beta) perturbation FEM: the periodic primary state and the streaming mean from the same
ALE-FSI forms as the time-domain runs, without time stepping (issue 12), on the monolithic problem
of alefsi.fem.monolithic (unknowns w = (v, p, uhat), its residual R(w, wdot; p_in) with d/dt an
argument, its row treatment).  With p_in = p0 cos T:
  order beta    (A + i B) w1hat = -b,  A = dR/dw, B = dR/dwdot at rest, b the inlet load at p0 (rows
                treated: Dirichlet and kinematic rows replaced); w1(T) = Re[w1hat e^{iT}],
                wdot1(T) = Re[i w1hat e^{iT}];
  order beta^2  A <w2> = -<R2>, <R2> the cycle mean of the quadratic part of R at w1(T), every term
                included, the outlet backflow Min(a.n, 0) v too (MonolithicProblem.mean_forcing).
No time-discretisation and no transient error: the difference from the theory is the lubrication
approximation (and the discretisation in space); the difference from a time-domain run is its O(beta^2)
content and its time-stepping and transient error.  The mean is the mean at fixed REFERENCE points
(what the time-domain sampling and the published scripts report); at fixed spatial points it differs
by <uhat . grad p> (summary: P1_spatial_sim).  Serial only.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from alefsi.fem.monolithic import AMPLITUDE, N_PHASES, MonolithicProblem

__all__ = ["PerturbationSolver", "Perturbation", "N_PHASES", "AMPLITUDE"]


@dataclass
class Perturbation:
    """The two solutions as dof vectors of M (scaled units) and the sampled reductions."""
    w1: np.ndarray          # complex: w1(T) = Re[w1 e^{iT}]
    w2: np.ndarray          # real: the cycle mean <w2> at reference points
    p_in: tuple             # (complex amplitude, mean) of the inlet pressure (scaled units)
    timings: dict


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
    """The two linear solves of the perturbation method on a MonolithicProblem (one case; the
    problem, its compiled forms and sampling operators, is what a sweep reuses)."""

    def __init__(self, problem: MonolithicProblem):
        self.pb = problem
        self.case, self.num = problem.case, problem.num

    def mean_parts(self, w1) -> dict:
        """The cycle mean <w2> split by the block of the residual whose quadratic part drives it
        (fluid: advection, ALE geometry, stabilisation, backflow, inlet; solid: the material law's
        second order; mesh: the mesh-motion law's): the mean problem is linear in its forcing, so
        the parts add up to <w2> (pressure control)."""
        if self.case.control != "pressure":
            raise ValueError("mean_parts: pressure control only")
        pb = self.pb
        A, _, _ = pb.operators()
        L2 = pb.Keep @ A + pb.K_A + pb.I_bc
        return {name: _solve_real(L2, -(pb.Keep @ pb.mean_forcing(w1, form)))
                for name, form in pb.R_parts.items()}

    def solve(self) -> Perturbation:
        """Both orders.  Pressure control: p_in = p0 cos T.  Flow control (Appendix B): the inlet
        pressure is the unknown that makes the inlet flow rate q0 cos T (first order) and zero on
        average (the mean): a scalar Lagrange multiplier, one extra back-solve per order."""
        pb = self.pb
        t0 = time.perf_counter()
        A, B, b = pb.operators()
        t1 = time.perf_counter()
        keep, flow = pb.Keep, self.case.control == "flow"
        unit = pb.unit_load(b)                               # the load per unit inlet pressure
        # order beta: rows of A + iB replaced by the Dirichlet and kinematic rows
        L1 = (keep @ (A + 1j * B) + pb.K_A + 1j * pb.K_B + pb.I_bc).tocsc()
        x1 = _solve_complex(L1, unit.astype(complex))        # the response to p_in = e^{iT}
        p_hat = self.case.q0 / (pb.inflow @ x1) if flow else complex(self.case.p0)
        w1 = p_hat * x1
        t2 = time.perf_counter()
        # order beta^2: the cycle mean of the quadratic part, at a small amplitude s
        R2 = pb.mean_forcing(w1, p_hat=p_hat)
        t3 = time.perf_counter()
        self.mean_lu = _factor((keep @ A + pb.K_A + pb.I_bc).tocsc())   # kept: backflow_part
        if flow:                                             # <p_in2> so that the mean flux is zero
            y, x2 = (self.mean_lu.solve(r) for r in (-(keep @ R2), unit))
            p_mean = -(pb.inflow @ y) / (pb.inflow @ x2)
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
        pb = self.pb
        R2b = pb.mean_forcing(pert.w1, pb.backflow_form, p_hat=pert.p_in[0])
        return self.mean_lu.solve(-(pb.Keep @ R2b))
