"""Precomputed sampling operators (scipy.sparse).

A sampling operator is a sparse matrix M with `M @ values` giving values at stations, where `values`
are the local dof values (`Sampler.values(f)`; serial: `f.vector().get_local()`).  They are built once
from the dof coordinates of the space (P1: barycentric weights inside the cell that contains the
point), so a step costs a few sparse mat-vecs, not Python point evaluations.  Under MPI each point
belongs to the lowest rank whose cells contain it; the partial results are summed over ranks.

Height-averaged pressure at station Z: (1/h0) int_0^h0 p(Z, y) dy along the vertical line of the
REFERENCE domain (exact for P1: 2-point Gauss between edge crossings).  The mesh moves by O(beta h0), and dp/dy = O(eps^2),
so the difference from the average over the deformed height is O(beta eps^2), far below the RMSEs.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from alefsi.config.validate import CORNER_SPAN

from .health import opening
from .parallel import Par

__all__ = ["point_operator", "line_average_operator", "Sampler"]


def _locate(mesh, pts):
    """Local cell containing each point, -1 where this rank has none (or another rank owns it)."""
    import dolfin
    par = Par(mesh.mpi_comm())
    tree = mesh.bounding_box_tree()
    cells = np.full(len(pts), -1, dtype=np.int64)
    for i, (z, y) in enumerate(pts):
        c = tree.compute_first_entity_collision(dolfin.Point(float(z), float(y)))
        if c < mesh.num_cells():
            cells[i] = c
    owner = par.min_array(np.where(cells >= 0, par.rank, par.size).astype(np.int64))
    if np.any(owner == par.size):
        z, y = pts[int(np.argmax(owner == par.size))]
        raise RuntimeError(f"sampling point ({z:.6g}, {y:.6g}) lies outside the mesh")
    cells[owner != par.rank] = -1
    return cells


def point_operator(space, ncols, pts, cells=None):
    """Sparse (npts x local dofs) matrix evaluating the P1 (sub)space `space` at points `pts`
    (rows of points owned by another rank are zero)."""
    mesh = space.mesh()
    if cells is None:
        cells = _locate(mesh, pts)
    dm = space.dofmap()
    xy, cv = mesh.coordinates(), mesh.cells()
    pts = np.asarray(pts, dtype=float).reshape(-1, 2)
    rows = np.nonzero(np.asarray(cells) >= 0)[0]
    c = np.asarray(cells)[rows]
    uc, inv = np.unique(c, return_inverse=True)
    cd = np.array([dm.cell_dofs(int(k)) for k in uc], dtype=np.int64).reshape(len(uc), 3 if
                                                                                 len(uc) == 0 else -1)
    if cd.shape[1] != 3:
        raise ValueError("point_operator expects a scalar P1 (sub)space on triangles")
    dofs = cd[inv]                                  # P1: local dof j sits at the cell's vertex j
    X = xy[cv[c]]                                   # (n, 3, 2) vertices of each point's cell
    x, y = pts[rows, 0], pts[rows, 1]
    (x1, y1), (x2, y2), (x3, y3) = X[:, 0].T, X[:, 1].T, X[:, 2].T
    det = (y2 - y3) * (x1 - x3) + (x3 - x2) * (y1 - y3)
    l1 = ((y2 - y3) * (x - x3) + (x3 - x2) * (y - y3)) / det
    l2 = ((y3 - y1) * (x - x3) + (x1 - x3) * (y - y3)) / det
    lam = np.column_stack([l1, l2, 1.0 - l1 - l2])  # barycentric coordinates
    return sp.csr_matrix((lam.ravel(), (np.repeat(rows, 3), dofs.ravel())), shape=(len(pts), ncols))


def _edges(mesh):
    """(za, zb, ya, yb) of every local edge (built once per call of line_average_operator)."""
    xy = mesh.coordinates()
    mesh.init(1, 0)
    ev = np.array(mesh.topology()(1, 0)(), dtype=np.int64).reshape(-1, 2)
    return xy[ev[:, 0], 0], xy[ev[:, 1], 0], xy[ev[:, 0], 1], xy[ev[:, 1], 1]


def _crossings(mesh, z, y0, y1, edges=None):
    """Sorted y of the points where the vertical line x[0] = z crosses mesh edges, in [y0, y1]."""
    za, zb, ya, yb = _edges(mesh) if edges is None else edges
    lo, hi = np.minimum(za, zb), np.maximum(za, zb)
    hit = (lo <= z) & (z <= hi)
    ys = [y0, y1]
    flat = hit & (hi - lo <= 1e-14 * max(1.0, abs(z)))           # vertical edges on the line
    ys += list(ya[flat]) + list(yb[flat])
    sl = hit & ~flat
    s_ = (z - za[sl]) / (zb[sl] - za[sl])
    ys += list(ya[sl] + s_ * (yb[sl] - ya[sl]))
    ys = Par(mesh.mpi_comm()).allgather_concat(np.array(ys, dtype=float))   # crossings on every rank
    ys = np.unique(np.clip(ys, y0, y1))
    keep = np.concatenate([[True], np.diff(ys) > 1e-12 * (y1 - y0)])
    return ys[keep]


def line_average_operator(space, ncols, Zs, y0, y1):
    """Sparse (nZ x ndofs): (1/(y1-y0)) int_y0^y1 f(Z, y) dy, exact for P1 (2-point Gauss on each
    piece between the crossings of the line with mesh edges)."""
    mesh = space.mesh()
    g = np.array([-1.0, 1.0]) / np.sqrt(3.0)
    rows, pts, wts = [], [], []
    mesh_edges = _edges(mesh)
    for k, z in enumerate(Zs):
        edges = _crossings(mesh, z, y0, y1, mesh_edges)
        mid, half = 0.5 * (edges[1:] + edges[:-1]), 0.5 * (edges[1:] - edges[:-1])
        ys = (mid[:, None] + half[:, None] * g[None, :]).ravel()
        pts += [(z, y) for y in ys]
        wts += list(np.repeat(half, 2) / (y1 - y0))
        rows += [k] * len(ys)
    P = point_operator(space, ncols, np.array(pts))
    R = sp.csr_matrix((wts, (rows, np.arange(len(pts)))), shape=(len(Zs), len(pts)))
    return (R @ P).tocsr()


class Sampler:
    """Station operators of the reduced outputs (built once), for a space layout of
    alefsi.fem.channel (quasi-direct: (v, p) in W and uhat in Vm; monolithic: all in M)."""

    def __init__(self, cm, layout, n_stations: int):
        l, h0 = cm.length, cm.h0
        tol = 1e-9 * l
        self.Z = np.linspace(0.0, 1.0, n_stations)
        zs = np.clip(self.Z * l, tol, l - tol)
        self.par = Par(cm.mesh.mpi_comm())
        # columns: every local dof, owned and ghost (serial: all dofs)
        vp_cols = len(layout.vp_space.dofmap().tabulate_local_to_global_dofs())
        u_cols = len(layout.u_space.dofmap().tabulate_local_to_global_dofs())
        self.P_avg = line_average_operator(layout.p, vp_cols, zs, 0.0, h0)
        self.Q_ends = h0 * line_average_operator(layout.v.sub(0), vp_cols, np.array([tol, l - tol]),
                                                 0.0, h0)
        ipts = np.column_stack([zs, np.full_like(zs, h0)])
        self.Uz = point_operator(layout.uhat.sub(0), u_cols, ipts)
        self.Uy = point_operator(layout.uhat.sub(1), u_cols, ipts)
        # u_z at the interface points CORNER_SPAN h0 from the inlet and the outlet plane
        s = CORNER_SPAN * h0
        self.U_corner = point_operator(layout.uhat.sub(0), u_cols, np.array([[s, h0], [l - s, h0]]))
        self.h0 = h0

    def values(self, function):
        """Local dof values (owned and ghost) of a Function: the argument of the methods below."""
        return self.par.local_values(function)

    def pressure(self, vp_values):
        return self.par.sum(self.P_avg @ vp_values)

    def flow_rates(self, vp_values):
        return self.par.sum(self.Q_ends @ vp_values)

    def interface(self, uhat_values):
        return self.par.sum(self.Uy @ uhat_values), self.par.sum(self.Uz @ uhat_values)

    def corner_opening(self, uhat_values) -> tuple:
        """(opening, end) of the fluid's corners at the clamped ends (alefsi.fem.health.opening;
        collective under MPI)."""
        return opening(*self.par.sum(self.U_corner @ uhat_values), self.h0)

    def reduced(self, vp_values, uhat_values, case) -> dict:
        """The reduced outputs of one state in the paper's scalings (Case.output_scales): P = p/p0
        height-averaged, U = u/(beta h0) at the interface, Q = q l mu_f/(p0 h0^3) at the ends."""
        sc = case.output_scales
        uy, uz = self.interface(uhat_values)
        q_in, q_out = self.flow_rates(vp_values)
        return {"P": self.pressure(vp_values) / sc["P"], "UY": uy / sc["U"], "UZ": uz / sc["U"],
                "Q_in": q_in / sc["Q"], "Q_out": q_out / sc["Q"]}
