"""Reference-domain meshes: fluid 0<y<h0, solid h0<y<h0+b0, 0<z<l, conforming at y = h0.

`build_mesh(case, numerics) -> ChannelMesh` with cell markers (Ids.FLUID, Ids.SOLID) and facet
markers (Ids.INLET, ... , Ids.INTERFACE).  Coordinates: x[0] = z (axial), x[1] = y (vertical).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from alefsi.config import launcher
from alefsi.fem.parallel import Par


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


def _structured(case, numerics, comm):
    import dolfin
    nz, nyf, nys = numerics.nz, numerics.ny_fluid, numerics.ny_solid
    ny = nyf + nys
    mesh = dolfin.RectangleMesh(comm, dolfin.Point(0.0, 0.0), dolfin.Point(case.length, float(ny)), nz,
                                ny, "right")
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


def mshr_geometry(case, numerics):
    """(l, h0, b0, unit): the rectangle mshr meshes and the length unit its coordinates are divided by.

    mshr is not scale-invariant: with mshr_units="si" the domain is meshed in metres (as the
    published scripts do) and the coordinates are divided by h0, which reproduces their mesh
    (the paper's case gamma = 1 at resolution 200: 15,140 cells, as theirs)."""
    unit, (h0, b0, l) = 1.0, (case.h0, case.b0, case.length)
    if numerics.mshr_units == "si":
        pc, unit = case.physical, case.si_units.length
        # the dimensional values themselves: CGAL's mesh changes with the last bit of a corner
        h0, b0, l = (pc.h0, pc.b0, pc.l) if pc is not None else (h0 * unit, b0 * unit, l * unit)
    return l, h0, b0, unit


def generate_mshr(l, h0, b0, unit, resolution):
    """Serial mshr mesh of [0, l] x [0, h0 + b0] with the solid [0, l] x [h0, h0 + b0] as a fitted
    subdomain (conforming at y = h0), coordinates divided by `unit`."""
    import dolfin
    import mshr
    domain = mshr.Rectangle(dolfin.Point(0.0, 0.0), dolfin.Point(l, h0 + b0))
    domain.set_subdomain(1, mshr.Rectangle(dolfin.Point(0.0, h0), dolfin.Point(l, h0 + b0)))
    mesh = mshr.generate_mesh(domain, resolution)
    if unit != 1.0:
        mesh.coordinates()[:] /= unit
        mesh.bounding_box_tree().build(mesh)
    return mesh


def _mshr(case, numerics, comm):
    """The mshr mesh; in an MPI job generated once by a serial process, written to XDMF (a cache
    keyed by the geometry; written atomically, so ranks of independent cases may share it) and read
    back on `comm` (mshr cannot distribute a mesh with subdomains, nor run inside an MPI job)."""
    import dolfin
    geom = (*mshr_geometry(case, numerics), numerics.resolution)
    if dolfin.MPI.size(dolfin.MPI.comm_world) == 1:
        return generate_mshr(*geom)
    path = _mshr_cache(geom)
    if dolfin.MPI.rank(comm) == 0 and not path.exists():
        _generate_in_subprocess(geom, path)
    comm.Barrier()
    if not path.exists():
        raise RuntimeError(f"mshr mesh {path} was not written (see the error above)")
    mesh = dolfin.Mesh(comm)
    with dolfin.XDMFFile(comm, str(path)) as f:
        f.read(mesh)
    return mesh


def _mshr_cache(geom):
    import hashlib
    import os
    from pathlib import Path
    key = hashlib.sha256(repr(tuple(float(x) for x in geom)).encode()).hexdigest()[:20]
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "alefsi" / "meshes"
    return root / f"mshr-{key}.xdmf"


def _generate_in_subprocess(geom, path) -> None:
    """Run this module serially (outside the MPI job) to write the mesh; atomic rename of both files."""
    import subprocess
    import sys
    env = launcher.without_launcher()
    path.parent.mkdir(parents=True, exist_ok=True)
    r = subprocess.run([sys.executable, "-m", "alefsi.fem.mesh", str(path), *map(repr, geom)],
                       env=env, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"serial mshr generation failed: {r.stderr.strip().splitlines()[-1:]}")


def _write_mshr(path, l, h0, b0, unit, resolution) -> None:
    import os
    from pathlib import Path

    import dolfin
    mesh = generate_mshr(l, h0, b0, unit, resolution)
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}")
    with dolfin.XDMFFile(dolfin.MPI.comm_self, str(tmp) + ".xdmf") as f:
        f.write(mesh)
    # the .xdmf names its .h5: write under the final stem's data file name
    text = Path(str(tmp) + ".xdmf").read_text().replace(tmp.name + ".h5", path.stem + ".h5")
    os.replace(str(tmp) + ".h5", path.with_suffix(".h5"))
    Path(str(tmp) + ".xdmf").write_text(text)
    os.replace(str(tmp) + ".xdmf", path)


def build_mesh(case, numerics, comm=None) -> ChannelMesh:
    """Mesh of the reference domain with cell and facet markers (raises if not conforming at y=h0);
    on `comm` (default: MPI.comm_world, every rank of the job; MPI.comm_self: this rank alone, a case
    among independent ones)."""
    import dolfin
    comm = dolfin.MPI.comm_world if comm is None else comm
    mesh = _structured(case, numerics, comm) if numerics.mesh == "structured" else \
        _mshr(case, numerics, comm)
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


if __name__ == "__main__":            # python -m alefsi.fem.mesh OUT.xdmf l h0 b0 unit resolution
    import sys
    _out, *_g = sys.argv[1:]
    _write_mshr(_out, *map(float, _g[:4]), int(float(_g[4])))
