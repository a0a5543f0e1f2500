"""Precomputed sampling operators (scipy.sparse) and cycle reductions.

A sampling operator is a sparse matrix M with `M @ u.vector().get_local()` giving values at stations.
They are built once from the dof coordinates of the space (P1: barycentric weights inside the cell
that contains the point), so a step costs a few sparse mat-vecs, not Python point evaluations.

Height-averaged pressure at station Z: (1/h0) int_0^h0 p(Z, y) dy along the vertical line of the
REFERENCE domain (exact for P1: 2-point Gauss between edge crossings).  The mesh moves by O(beta h0), and dp/dy = O(eps^2),
so the difference from the average over the deformed height is O(beta eps^2), far below the RMSEs.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

__all__ = ["point_operator", "line_average_operator", "Sampler", "cycle_mean", "first_harmonic"]


def _locate(mesh, pts):
    import dolfin
    tree = mesh.bounding_box_tree()
    cells = np.empty(len(pts), dtype=np.int64)
    for i, (z, y) in enumerate(pts):
        c = tree.compute_first_entity_collision(dolfin.Point(float(z), float(y)))
        if c >= mesh.num_cells():
            raise RuntimeError(f"sampling point ({z:.6g}, {y:.6g}) lies outside the mesh")
        cells[i] = c
    return cells


def point_operator(space, dof_coords, pts, cells=None):
    """Sparse (npts x ndofs) matrix evaluating the P1 (sub)space `space` at points `pts`."""
    mesh = space.mesh()
    if cells is None:
        cells = _locate(mesh, pts)
    dm = space.dofmap()
    rows, cols, vals = [], [], []
    for i, (c, pt) in enumerate(zip(cells, pts)):
        dofs = np.asarray(dm.cell_dofs(int(c)))
        if len(dofs) != 3:
            raise ValueError("point_operator expects a scalar P1 (sub)space on triangles")
        X = dof_coords[dofs]                       # 3 x 2
        A = np.array([[X[0, 0], X[1, 0], X[2, 0]], [X[0, 1], X[1, 1], X[2, 1]], [1.0, 1.0, 1.0]])
        lam = np.linalg.solve(A, np.array([pt[0], pt[1], 1.0]))
        rows += [i, i, i]
        cols += list(dofs)
        vals += list(lam)
    return sp.csr_matrix((vals, (rows, cols)), shape=(len(pts), dof_coords.shape[0]))


def _crossings(mesh, z, y0, y1):
    """Sorted y of the points where the vertical line x[0] = z crosses mesh edges, in [y0, y1]."""
    xy = mesh.coordinates()
    mesh.init(1, 0)
    ev = np.array(mesh.topology()(1, 0)(), dtype=np.int64).reshape(-1, 2)
    za, zb = xy[ev[:, 0], 0], xy[ev[:, 1], 0]
    ya, yb = xy[ev[:, 0], 1], xy[ev[:, 1], 1]
    lo, hi = np.minimum(za, zb), np.maximum(za, zb)
    hit = (lo <= z) & (z <= hi)
    ys = [y0, y1]
    flat = hit & (hi - lo <= 1e-14 * max(1.0, abs(z)))           # vertical edges on the line
    ys += list(ya[flat]) + list(yb[flat])
    sl = hit & ~flat
    s_ = (z - za[sl]) / (zb[sl] - za[sl])
    ys += list(ya[sl] + s_ * (yb[sl] - ya[sl]))
    ys = np.unique(np.clip(np.array(ys), y0, y1))
    keep = np.concatenate([[True], np.diff(ys) > 1e-12 * (y1 - y0)])
    return ys[keep]


def line_average_operator(space, dof_coords, Zs, y0, y1):
    """Sparse (nZ x ndofs): (1/(y1-y0)) int_y0^y1 f(Z, y) dy, exact for P1 (2-point Gauss on each
    piece between the crossings of the line with mesh edges)."""
    mesh = space.mesh()
    g = np.array([-1.0, 1.0]) / np.sqrt(3.0)
    rows, pts, wts = [], [], []
    for k, z in enumerate(Zs):
        edges = _crossings(mesh, z, y0, y1)
        mid, half = 0.5 * (edges[1:] + edges[:-1]), 0.5 * (edges[1:] - edges[:-1])
        ys = (mid[:, None] + half[:, None] * g[None, :]).ravel()
        pts += [(z, y) for y in ys]
        wts += list(np.repeat(half, 2) / (y1 - y0))
        rows += [k] * len(ys)
    P = point_operator(space, dof_coords, np.array(pts))
    R = sp.csr_matrix((wts, (rows, np.arange(len(pts)))), shape=(len(Zs), len(pts)))
    return (R @ P).tocsr()


class Sampler:
    """Station operators for the reduced time series (built once)."""

    def __init__(self, cm, W, Vm, n_stations: int):
        l, h0 = cm.length, cm.h0
        tol = 1e-9 * l
        self.Z = np.linspace(0.0, 1.0, n_stations)
        zs = np.clip(self.Z * l, tol, l - tol)
        wc = W.tabulate_dof_coordinates().reshape(-1, 2)
        mc = Vm.tabulate_dof_coordinates().reshape(-1, 2)
        self.P_avg = line_average_operator(W.sub(1), wc, zs, 0.0, h0)
        self.Q_ends = h0 * line_average_operator(W.sub(0).sub(0), wc, np.array([tol, l - tol]),
                                                 0.0, h0)
        ipts = np.column_stack([zs, np.full_like(zs, h0)])
        self.Uz = point_operator(Vm.sub(0), mc, ipts)
        self.Uy = point_operator(Vm.sub(1), mc, ipts)

    def pressure(self, vp_vec):
        return self.P_avg @ vp_vec

    def flow_rates(self, vp_vec):
        return self.Q_ends @ vp_vec

    def interface(self, uhat_vec):
        return self.Uy @ uhat_vec, self.Uz @ uhat_vec


# --------------------------------------------------------------------------- reductions
def cycle_mean(series: np.ndarray, steps_per_cycle: int, cycle: int = -1) -> np.ndarray:
    """Mean over one cycle of samples taken at t_n = n dt, n = 1..N (rectangle rule on the period)."""
    n = series.shape[0] // steps_per_cycle
    c = n + cycle if cycle < 0 else cycle
    if not 0 <= c < n:
        raise ValueError(f"cycle {cycle} not available ({n} complete cycles)")
    return series[c * steps_per_cycle:(c + 1) * steps_per_cycle].mean(axis=0)


def first_harmonic(series: np.ndarray, times: np.ndarray, steps_per_cycle: int) -> np.ndarray:
    """Complex amplitude A over the last cycle with series ~ Re[A e^{iT}]: A = (1/pi) int f e^{-iT} dT."""
    s = series[-steps_per_cycle:]
    T = times[-steps_per_cycle:]
    e = np.exp(-1j * T)
    return 2.0 * np.tensordot(e, s, axes=(0, 0)) / steps_per_cycle
