"""The algebraic mesh motion of the channel (Numerics.mesh_motion = "algebraic"): the fluid mesh
follows the interface along vertical lines,

    uhat(z, y) = (y / h0) u_I(z)        (0 <= y <= h0),

u_I the interface displacement (piecewise linear in z through the interface vertices), uhat = u_s
on the solid (interface included).  A linear map of the solid's displacement, built once as a sparse
matrix: no mesh Newton, nothing to diverge.  Its Jacobian in the continuum is
    det F = (1 + s u_z') (1 + u_y/h0) - s u_y' u_z/h0,    s = y/h0, ' = d/dz of u_I,
so a fluid cell folds only where the channel's own geometry does (the gap closes, u_y -> -h0, or the
interface's axial stretch 1 + u_z' -> 0); on the structured mesh every fluid vertex sits on the
vertical line of an interface vertex and the discrete map is that of the continuum vertex by vertex.
The bottom (y = 0) and the ends (u_I = 0 at the clamped corners) stay fixed, which satisfies both
mesh_bc choices.  Serial only (the interface of another rank's part is not gathered).
"""
from __future__ import annotations

import numpy as np

__all__ = ["AlgebraicMeshMap"]


class AlgebraicMeshMap:
    """uhat = A u_s with A the vertical-line extension (module docstring), on the P1 vector space Vm
    of the mesh displacement."""

    def __init__(self, Vm, h0: float, tol: float):
        import scipy.sparse as sp
        X = Vm.tabulate_dof_coordinates().reshape(-1, 2)
        n = X.shape[0]
        rows, cols, vals = [], [], []
        for k in range(2):
            dofs = np.asarray(Vm.sub(k).dofmap().dofs(), dtype=np.int64)
            y = X[dofs, 1]
            solid = dofs[y > h0 - tol]                       # the solid, interface included
            itf = dofs[np.abs(y - h0) <= tol]
            itf = itf[np.argsort(X[itf, 0], kind="stable")]
            if len(itf) < 2:
                raise RuntimeError("the algebraic mesh map found no interface")
            zi = X[itf, 0]
            fluid = dofs[y < h0 - tol]
            z, s = X[fluid, 0], np.clip(X[fluid, 1] / h0, 0.0, 1.0)
            j = np.clip(np.searchsorted(zi, z, side="right") - 1, 0, len(zi) - 2)
            w = np.clip((z - zi[j]) / (zi[j + 1] - zi[j]), 0.0, 1.0)
            rows += [solid, fluid, fluid]
            cols += [solid, itf[j], itf[j + 1]]
            vals += [np.ones(len(solid)), s * (1.0 - w), s * w]
        self.A = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                               shape=(n, n))

    def apply(self, us_target, uhat, bcs=()) -> None:
        """uhat = A u_s (us_target: the solid displacement, meaningful on the solid), then the
        mesh's own conditions (they hold already; applied so that they hold exactly)."""
        vec = uhat.vector()
        vec.set_local(self.A @ us_target.vector().get_local())
        vec.apply("insert")
        for bc in bcs:
            bc.apply(vec)
