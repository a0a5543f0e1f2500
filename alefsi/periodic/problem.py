"""The adapter of the harmonic-balance algorithm: the monolithic (v, p, uhat) problem of the
perturbation solver (alefsi.perturbation.solver: its forms on the channel problem's monolithic
layout, its Dirichlet and kinematic rows), seen as a residual with d/dt as an argument.

    dim                     number of dofs n of M
    residual(w, wdot, p_in) R as an ndarray (all rows, no row treatment)
    jacobians(w, wdot, p_in) (dR/dw, dR/dwdot) as scipy CSR
    rest_operators()        (A0, B0, b): the Jacobians at rest and the inlet load at p_in = p0
    mean_forcing(w1)        the perturbation solver's <R2> at the first-order state w1
    keep                    0/1 vector: rows of R kept (0 on Dirichlet and kinematic rows)
    K_A, K_B, I_bc          the kinematic rows (K_A w + K_B wdot = v - duhat/dt) and Dirichlet rows
    bc_rows, inlet_rows     the Dirichlet rows; the rows with w = p_in (inlet "dirichlet-p")
    p0, load_norm           the pressure amplitude and |b|_2
    sample(x), Z            the reduced samples (P, UY, UZ, Q_in, Q_out) of one state, scaled as
                            the other methods, at the stations Z
    min_det_F(x)            the smallest det(I + grad uhat) of one state
    snapshot(x, t)          vertex fields of one state (snapshot_T0.npz)
"""
from __future__ import annotations

import numpy as np

from alefsi.fem.snapshot import vertex_fields
from alefsi.perturbation.solver import PerturbationSolver

__all__ = ["MonolithicProblem"]


class MonolithicProblem:
    """The monolithic residual of one case (module docstring); `solver`: a PerturbationSolver of
    the same mesh to reuse (a sweep), set to `case`."""

    def __init__(self, case, numerics, solver: PerturbationSolver = None, comm=None):
        self.case, self.num = case, numerics
        if solver is None:
            solver = PerturbationSolver(case, numerics, comm=comm)
        else:
            solver.set_case(case)
        self._s = s = solver
        self.dim = s.M.dim()
        self.keep = s._keep.diagonal().copy()
        self.K_A, self.K_B, self.I_bc = s._K_A.tocsr(), s._K_B.tocsr(), s._I_bc.tocsr()
        self.bc_rows, self.inlet_rows = s.bc_rows, s.inlet_rows
        self.p0 = case.p0
        self._rest = None
        self._cells = None

    def same_mesh(self, case) -> bool:
        return self._s.same_mesh(case)

    def for_case(self, case) -> "MonolithicProblem":
        """The same mesh, spaces and forms for another case of that mesh (a sweep)."""
        return MonolithicProblem(case, self.num, solver=self._s)

    # ---- residual and Jacobians
    def residual(self, w, wdot, p_in: float) -> np.ndarray:
        return self._s.residual(w, wdot, p_in)

    def jacobians(self, w, wdot, p_in: float):
        return self._s.jacobians(w, wdot, p_in)

    def rest_operators(self):
        if self._rest is None:
            self._rest = self._s.operators()
        return self._rest

    @property
    def load_norm(self) -> float:
        return float(np.linalg.norm(self.rest_operators()[2]))

    def mean_forcing(self, w1) -> np.ndarray:
        return self._s.mean_forcing(w1)

    # ---- reductions
    @property
    def sampler(self):
        return self._s.sampler

    @property
    def Z(self):
        return self.sampler.Z

    def sample(self, x) -> dict:
        return self.sampler.reduced(x, x, self.case)

    def min_det_F(self, x) -> float:
        """min over the cells of det(I + grad uhat) of one state (P1: constant per cell): the
        mesh map (fluid) and the solid deformation gradient (solid); <= 0 is an inverted cell."""
        s = self._s
        if self._cells is None:
            mesh = s.cm.mesh
            xy, cv = mesh.coordinates(), mesh.cells()
            dz = [np.asarray(s.M.sub(2).sub(c).dofmap().entity_dofs(mesh, 0), dtype=np.int64)[cv]
                  for c in (0, 1)]                      # (cells, 3): the dof at each vertex
            X = xy[cv]                                          # (cells, 3, 2)
            E = np.stack([X[:, 1] - X[:, 0], X[:, 2] - X[:, 0]], axis=1)   # rows: edge vectors
            self._cells = (dz, np.linalg.inv(E))
        dz, Einv = self._cells
        # u at the vertices -> du along the edges -> grad u = Einv @ du (per component)
        G = np.stack([Einv @ np.stack([x[d[:, 1]] - x[d[:, 0]], x[d[:, 2]] - x[d[:, 0]]],
                                       axis=1)[:, :, None] for d in dz], axis=1)[..., 0]
        F = np.eye(2)[None] + G                                 # F[c, i, j] = delta + du_i/dy_j
        return float(np.min(np.linalg.det(F)))

    def mesh_info(self) -> dict:
        s = self._s
        return {"cells": s.cm.mesh.num_cells(), "dofs": s.M.dim(), "vertices": s.cm.mesh.num_vertices()}

    def snapshot(self, x, t) -> dict:
        import dolfin
        s = self._s
        f = dolfin.Function(s.M)
        f.vector().set_local(np.asarray(x, dtype=float))
        f.vector().apply("insert")
        v, p, u = f.split(deepcopy=True)[:3]      # (the mixed solid's p_s last)
        snap = vertex_fields(s.cm, v, u, s.par, p=p)
        snap["t"] = np.array(t)
        return snap
