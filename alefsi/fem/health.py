"""Health checks of a state, at every step: NaN/Inf in the unknowns and inverted elements.

P1 mesh displacement: F = I + grad uhat is constant per triangle and det F is the ratio of the
deformed to the reference signed area, exact.  Fluid and solid alike (uhat = u_s on the solid).
Collective under MPI (the global minimum and where it is).

The opening of the fluid's corners at the clamped ends (issue 26): the solid is clamped at z = 0
and z = l, where the fluid's inlet and outlet planes meet the interface.  At large beta, in the
suction phase, the wall is pulled into the channel right next to the clamp: the interface there
turns steeply down (68-75 degrees below the horizontal at beta 0.25, (gamma, Wo) = (1, 2); along
its arc it is stretched, by ~1.3) and its points move toward the inlet plane.  `corner_opening` is
the axial distance from the end plane of the interface point CORNER_SPAN h0 from it, over its
distance at rest: 1 at rest, 0 when the wall is vertical there and that point reaches the plane,
where the fluid region at the corner pinches shut and the model (fluid bounded by the fixed end
plane) has no state beyond (bench/results/corner.md; docs/harmonic-balance.md, Strong deformation).
"""
from __future__ import annotations

import numpy as np

from alefsi.config.validate import CORNER_NEAR_CLOSED, CORNER_SPAN
from alefsi.errors import SolverError

__all__ = ["MeshHealth", "opening", "corner_opening", "corner_note"]


def opening(u_z_inlet: float, u_z_outlet: float, h0: float) -> tuple:
    """(opening, end) from the axial displacements of the interface points CORNER_SPAN h0 from the
    inlet and from the outlet plane: (s + u_z)/s at the inlet, (s - u_z)/s at the outlet (s =
    CORNER_SPAN h0); the smaller, and which end ("inlet"/"outlet").  1 at rest, 0 when that point
    has reached its end plane.  alefsi.fem.sampling.Sampler.corner_opening samples them."""
    s = CORNER_SPAN * h0
    inlet, outlet = (s + float(u_z_inlet)) / s, (s - float(u_z_outlet)) / s
    return (inlet, "inlet") if inlet <= outlet else (outlet, "outlet")


def corner_opening(z, u_z, h0: float, length: float) -> tuple:
    """`opening` of the fluid's corners at the clamped ends (module docstring) from the interface
    vertices (z, u_z: their reference z and axial displacement, in any order), u_z interpolated
    linearly between them at CORNER_SPAN h0 from each end."""
    z, u_z = np.asarray(z, dtype=float), np.asarray(u_z, dtype=float)
    order = np.argsort(z)
    z, u_z = z[order], u_z[order]
    s = CORNER_SPAN * h0
    return opening(np.interp(s, z, u_z), np.interp(length - s, z, u_z), h0)


def corner_note(opening_end) -> str:
    """The failure messages' words on a nearly shut corner ('' unless its opening is below
    CORNER_NEAR_CLOSED): the time domain and harmonic balance say the same."""
    value, end = opening_end
    if not value < CORNER_NEAR_CLOSED:
        return ""
    return (f"the fluid's {end} corner is {value:.2f} open (the wall nearly vertical at the clamp; "
            f"at 0 it pinches shut: the model's limit, docs/harmonic-balance.md)")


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
