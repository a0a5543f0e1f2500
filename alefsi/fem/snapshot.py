"""Vertex fields of a solver's current state on the reference mesh (for the contour figures).

Scaled units: p, v_z, v_y, u_z, u_y at the vertices, with the topology and the cell domains.
Collective under MPI: rank 0 gets every rank's part (vertices on partition boundaries appear once
per rank, which triangulation plots do not mind); other ranks get None.
"""
from __future__ import annotations

import numpy as np

__all__ = ["snapshot"]


def snapshot(solver):
    mesh = solver.cm.mesh
    nv = mesh.num_vertices()
    v_f, p_f = solver.vp.split(deepcopy=True)
    vv = v_f.compute_vertex_values(mesh).reshape(2, nv)
    uu = solver.uhat.compute_vertex_values(mesh).reshape(2, nv)
    snap = {"coordinates": mesh.coordinates().copy(), "triangles": mesh.cells().astype(np.int64),
            "cell_domain": solver.cm.cells.array().astype(np.int64),
            "p": p_f.compute_vertex_values(mesh), "vz": vv[0], "vy": vv[1],
            "uz": uu[0], "uy": uu[1]}
    par = solver.par
    if par.serial:
        return snap
    parts = par.comm.gather(snap, root=0)
    if not par.root:
        return None
    offsets = np.cumsum([0] + [len(q["coordinates"]) for q in parts[:-1]])
    out = {k: np.concatenate([q[k] for q in parts]) for k in snap if k != "triangles"}
    out["triangles"] = np.concatenate([q["triangles"] + o for q, o in zip(parts, offsets)])
    return out
