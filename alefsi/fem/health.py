"""Health checks of a state, at every step: NaN/Inf in the unknowns and inverted elements.

P1 mesh displacement: F = I + grad uhat is constant per triangle and det F is the ratio of the
deformed to the reference signed area, exact.  Fluid and solid alike (uhat = u_s on the solid).
Collective under MPI (the global minimum and where it is).
"""
from __future__ import annotations

import numpy as np

from alefsi.errors import SolverError

__all__ = ["MeshHealth"]


def _signed_area(x, tri):
    a, b, c = x[tri[:, 0]], x[tri[:, 1]], x[tri[:, 2]]
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


class MeshHealth:
    """det F of x = y + uhat per cell, and the finiteness of the unknowns."""

    def __init__(self, cm, Vm, par):
        import dolfin
        self.par = par
        self.tri = cm.mesh.cells().astype(np.int64)
        self.y = cm.mesh.coordinates().copy()
        self.v2d = dolfin.vertex_to_dof_map(Vm).reshape(-1, 2)
        self.area0 = _signed_area(self.y, self.tri)

    def min_det_F(self, uhat):
        """(min over cells of det F, cell index, its midpoint)."""
        u = self.par.local_values(uhat)[self.v2d]
        J = _signed_area(self.y + u, self.tri) / self.area0
        if len(J):
            i = int(np.argmin(J))
            J_min, mid = float(J[i]), tuple(self.y[self.tri[i]].mean(axis=0))
        else:                                  # a rank without cells
            i, J_min, mid = -1, float("inf"), (float("nan"), float("nan"))
        if not self.par.serial:
            J_min, i, mid = min(self.par.comm.allgather((J_min, i, mid)))
        return J_min, i, np.asarray(mid)

    def check(self, vp, uhat, h0: float, n: int, t: float, history) -> float:
        """SolverError at step n for NaN/Inf in (v, p) or uhat, or det F <= 0; else min det F."""
        for name, f in (("velocity/pressure", vp), ("mesh displacement", uhat)):
            bad = self.par.isum(np.sum(~np.isfinite(f.vector().get_local())))   # same on every rank
            if bad:
                raise SolverError(f"{name} holds {bad} NaN/Inf values", n, t, history)
        J, i, mid = self.min_det_F(uhat)
        if not J > 0.0:
            where = "solid" if mid[1] > h0 else "fluid"
            raise SolverError(f"inverted element: det F = {J:.3e} in a {where} cell at (z, y) = "
                              f"({mid[0]:.4g}, {mid[1]:.4g}) h0", n, t, history)
        return J
