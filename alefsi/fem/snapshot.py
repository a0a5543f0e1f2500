"""Vertex fields of a state on the reference mesh (for the contour figures), the same for every
method: scaled p, v_z, v_y, u_z, u_y at the vertices, with the topology and the cell domains.
Collective under MPI: rank 0 gets every rank's part (vertices on partition boundaries appear once
per rank, which triangulation plots do not mind); other ranks get None.
"""
from __future__ import annotations

import numpy as np

__all__ = ["vertex_fields"]


def vertex_fields(cm, vp, uhat, par, p=None):
    """The snapshot of a state: vp the (v, p) Function of the quasi-direct layout and uhat the mesh
    displacement; or (monolithic) vp = v, p and uhat the three deep-copied sub-functions."""
    mesh = cm.mesh
    nv = mesh.num_vertices()
    if p is None:
        v_f, p_f = vp.split(deepcopy=True)[:2]          # (the mixed solid's p_s last)
    else:
        v_f, p_f = vp, p
    vv = v_f.compute_vertex_values(mesh).reshape(2, nv)
    uu = uhat.compute_vertex_values(mesh).reshape(2, nv)
    snap = {"coordinates": mesh.coordinates().copy(), "triangles": mesh.cells().astype(np.int64),
            "cell_domain": cm.cells.array().astype(np.int64),
            "p": p_f.compute_vertex_values(mesh), "vz": vv[0], "vy": vv[1],
            "uz": uu[0], "uy": uu[1]}
    if par.serial:
        return snap
    parts = par.comm.gather(snap, root=0)
    if not par.root:
        return None
    offsets = np.cumsum([0] + [len(q["coordinates"]) for q in parts[:-1]])
    out = {k: np.concatenate([q[k] for q in parts]) for k in snap if k != "triangles"}
    out["triangles"] = np.concatenate([q["triangles"] + o for q, o in zip(parts, offsets)])
    return out
