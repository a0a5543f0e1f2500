"""Reference-domain meshes: fluid 0<y<h0, solid h0<y<h0+b0, 0<z<l, conforming at y = h0.

`build_mesh(case, numerics) -> ChannelMesh` with cell markers (Ids.FLUID, Ids.SOLID) and facet
markers (Ids.INLET, ... , Ids.INTERFACE).  Coordinates: x[0] = z (axial), x[1] = y (vertical).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


class Ids:
    """The one table of subdomain (cell) and boundary (facet) ids."""
    FLUID = 1
    SOLID = 2
    INLET = 1          # z = 0, 0 < y < h0
    OUTLET = 2         # z = l, 0 < y < h0
    BOTTOM = 3         # y = 0 (rigid wall)
    SOLID_LEFT = 4     # z = 0, h0 < y < h0 + b0 (clamped)
    SOLID_RIGHT = 5    # z = l (clamped)
    SOLID_TOP = 6      # y = h0 + b0 (clamped)
    INTERFACE = 7      # y = h0, interior facets between fluid and solid cells


@dataclass
class ChannelMesh:
    mesh: object            # dolfin.Mesh
    cells: object           # MeshFunction("size_t", dim 2)
    facets: object          # MeshFunction("size_t", dim 1)
    h0: float
    b0: float
    length: float
    kind: str


def _structured(case, numerics):
    import dolfin
    nz, nyf, nys = numerics.nz, numerics.ny_fluid, numerics.ny_solid
    ny = nyf + nys
    mesh = dolfin.RectangleMesh(dolfin.Point(0.0, 0.0), dolfin.Point(case.length, float(ny)), nz, ny,
                                "right")
    xy = mesh.coordinates()
    eta = xy[:, 1]                      # row index as a float, 0..ny
    yf = grade(np.clip(eta / nyf, 0.0, 1.0), numerics.grade_y) * case.h0
    xy[:, 1] = np.where(eta <= nyf, yf, case.h0 + (eta - nyf) / nys * case.b0)
    xy[:, 0] = grade(xy[:, 0] / case.length, numerics.grade_z) * case.length
    mesh.bounding_box_tree().build(mesh)
    return mesh


def grade(xi, a: float):
    """Map [0, 1] -> [0, 1] clustering points toward both ends: x = xi - a sin(2 pi xi)/(2 pi).

    dx/dxi = 1 - a cos(2 pi xi): cells at the ends are (1 - a)/(1 + a) times those in the middle
    (a = 0: uniform; 0 <= a < 1 keeps the map monotone)."""
    if a == 0.0:
        return xi
    return xi - a * np.sin(2 * np.pi * xi) / (2 * np.pi)


def _mshr(case, numerics):
    import dolfin
    import mshr
    h0, b0, l = case.h0, case.b0, case.length
    domain = mshr.Rectangle(dolfin.Point(0.0, 0.0), dolfin.Point(l, h0 + b0))
    domain.set_subdomain(1, mshr.Rectangle(dolfin.Point(0.0, 0.0), dolfin.Point(l, h0)))
    domain.set_subdomain(2, mshr.Rectangle(dolfin.Point(0.0, h0), dolfin.Point(l, h0 + b0)))
    return mshr.generate_mesh(domain, numerics.resolution)


def build_mesh(case, numerics) -> ChannelMesh:
    """Mesh of the reference domain with cell and facet markers (raises if not conforming at y=h0)."""
    import dolfin
    mesh = _structured(case, numerics) if numerics.mesh == "structured" else _mshr(case, numerics)
    from .parallel import Par
    par = Par(mesh.mpi_comm())                  # under MPI a rank may hold no facet of a boundary
    h0, b0, l = case.h0, case.b0, case.length
    tol = 1e-8 * max(l, h0 + b0)
    xy = mesh.coordinates()
    cv = mesh.cells()
    ymin, ymax = xy[cv, 1].min(axis=1), xy[cv, 1].max(axis=1)
    bad = np.nonzero((ymin < h0 - tol) & (ymax > h0 + tol))[0]
    if par.isum(bad.size):
        raise RuntimeError(f"mesh is not conforming at the interface y = h0: {bad.size} cells cross it")
    cells = dolfin.MeshFunction("size_t", mesh, 2, 0)
    ymid = xy[cv, 1].mean(axis=1)
    cells.array()[:] = np.where(ymid < h0, Ids.FLUID, Ids.SOLID)

    mesh.init(1, 0)
    mesh.init(1, 2)
    fv = np.array(mesh.topology()(1, 0)(), dtype=np.int64).reshape(-1, 2)
    mid = xy[fv].mean(axis=1)
    z, y = mid[:, 0], mid[:, 1]
    dzf = np.abs(xy[fv[:, 0], 0] - xy[fv[:, 1], 0])
    dyf = np.abs(xy[fv[:, 0], 1] - xy[fv[:, 1], 1])
    horiz = dyf < tol
    vert = dzf < tol
    marks = np.zeros(len(fv), dtype=np.uintp)
    in_fluid = y < h0
    marks[vert & (z < tol) & in_fluid] = Ids.INLET
    marks[vert & (z > l - tol) & in_fluid] = Ids.OUTLET
    marks[vert & (z < tol) & ~in_fluid] = Ids.SOLID_LEFT
    marks[vert & (z > l - tol) & ~in_fluid] = Ids.SOLID_RIGHT
    marks[horiz & (y < tol)] = Ids.BOTTOM
    marks[horiz & (y > h0 + b0 - tol)] = Ids.SOLID_TOP
    marks[horiz & (np.abs(y - h0) < tol)] = Ids.INTERFACE
    facets = dolfin.MeshFunction("size_t", mesh, 1, 0)
    facets.array()[:] = marks
    for name in ("INLET", "OUTLET", "BOTTOM", "SOLID_LEFT", "SOLID_RIGHT", "SOLID_TOP", "INTERFACE"):
        if par.isum(np.sum(marks == getattr(Ids, name))) == 0:
            raise RuntimeError(f"no facets marked {name}: check the geometry (h0={h0}, b0={b0}, l={l})")
    return ChannelMesh(mesh=mesh, cells=cells, facets=facets, h0=h0, b0=b0, length=l,
                       kind=numerics.mesh)
