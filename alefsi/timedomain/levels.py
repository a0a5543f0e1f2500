"""The time levels of the time domain: (v, p) and uhat at t_{n+1}, t_n, t_{n-1}, and how a state
leaves and re-enters a run (retries, checkpoints) on any number of MPI ranks.

A checkpoint holds each level as a global vector in an order independent of the partition (by the
mesh's global vertex number, then component: every field is P1): dolfin's parallel dof numbering
follows the partition, which is not reproducible between runs, so any number of ranks can resume it.
"""
from __future__ import annotations

import numpy as np

from .checkpoint import STATE_FIELDS

__all__ = ["TimeLevels"]


class TimeLevels:
    """vp, vp_old, vp_old2 in W (v, p and the mixed solid's p_s) and uhat, uhat_old, uhat_old2 in Vm
    (names: STATE_FIELDS)."""

    def __init__(self, W, Vm, mesh, par):
        import dolfin
        self.W, self.Vm, self.mesh, self.par = W, Vm, mesh, par
        self.vp, self.vp_old, self.vp_old2 = dolfin.Function(W), dolfin.Function(W), dolfin.Function(W)
        self.uhat = dolfin.Function(Vm, name="uhat")
        self.uhat_old, self.uhat_old2 = dolfin.Function(Vm), dolfin.Function(Vm)
        self.functions = {"vp": self.vp, "vp_old": self.vp_old, "vp_old2": self.vp_old2,
                          "uhat": self.uhat, "uhat_old": self.uhat_old, "uhat_old2": self.uhat_old2}
        self._order = None

    def __getitem__(self, name: str):
        return self.functions[name]

    # ------------------------------------------------------------------ the step
    def shift(self) -> None:
        """t_n -> t_{n-1}, t_{n+1} -> t_n (the new level starts from the last one)."""
        self.vp_old2.assign(self.vp_old)
        self.vp_old.assign(self.vp)
        self.uhat_old2.assign(self.uhat_old)
        self.uhat_old.assign(self.uhat)

    def extrapolate_mesh(self) -> None:
        """Mesh predictor uhat = 2 uhat_n - uhat_{n-1} (saves ~1 coupling iteration; the converged
        state does not depend on it)."""
        self.uhat.vector().axpy(1.0, self.uhat_old.vector())
        self.uhat.vector().axpy(-1.0, self.uhat_old2.vector())

    def assign(self, fields: dict) -> None:
        """The current level (vp, uhat) from Functions of the same mesh by name (v, p, uhat and the
        mixed solid's p_s: ChannelProblem.fields of a monolithic state)."""
        import dolfin
        parts = [fields[k] for k in ("v", "p", "p_s") if k in fields]      # W's order
        dolfin.FunctionAssigner(self.W, [g.function_space() for g in parts]).assign(self.vp, parts)
        u = fields["uhat"]
        dolfin.FunctionAssigner(self.Vm, u.function_space()).assign(self.uhat, u)

    def copies(self, names) -> dict:
        return {k: self.functions[k].vector().copy() for k in names}

    def put(self, name: str, vector) -> None:
        f = self.functions[name].vector()
        f.zero()
        f.axpy(1.0, vector)

    # ------------------------------------------------------------------ states (retries, checkpoints)
    def get_state(self) -> dict:
        """Copies of every level as numpy arrays (this rank's owned part)."""
        return {f: self.functions[f].vector().get_local().copy() for f in STATE_FIELDS}

    def set_state(self, state: dict) -> None:
        for f in STATE_FIELDS:
            vec = self.functions[f].vector()
            vec.set_local(np.asarray(state[f], dtype=float))
            vec.apply("insert")

    def sizes(self) -> dict:
        """Global length of each level (a checkpoint holds the global vectors)."""
        return {f: self.functions[f].vector().size() for f in STATE_FIELDS}

    def ranges(self) -> dict:
        """This rank's (first, last + 1) global index of each level (serial: the whole)."""
        return {f: tuple(self.functions[f].vector().local_range()) for f in STATE_FIELDS}

    def order(self) -> dict:
        """Per level, its global dof indices in the partition-independent order (module docstring).
        Collective."""
        if self._order is None:
            leaves = [(0, 0), (0, 1), (1,)] + [(2,)] * (self.W.num_sub_spaces() == 3)   # p_s
            w = self._vertex_order(self.W, leaves)
            m = self._vertex_order(self.Vm, [(0,), (1,)])
            self._order = {f: (w if f.startswith("vp") else m) for f in STATE_FIELDS}
        return self._order

    def _vertex_order(self, V, leaves):
        gv = np.asarray(self.mesh.topology().global_indices(0), dtype=np.int64)
        dm = V.dofmap()
        r0, r1 = dm.ownership_range()
        l2g = np.asarray(dm.tabulate_local_to_global_dofs(), dtype=np.int64)
        keys, dofs = [], []
        for k, path in enumerate(leaves):
            S = V
            for i in path:
                S = S.sub(i)
            g = l2g[np.asarray(S.dofmap().entity_dofs(self.mesh, 0), dtype=np.int64)]
            own = (g >= r0) & (g < r1)
            keys.append(gv[own] * len(leaves) + k)
            dofs.append(g[own])
        keys = self.par.allgather_concat(np.concatenate(keys))
        dofs = self.par.allgather_concat(np.concatenate(dofs))
        if dofs.size != V.dim() or np.unique(keys).size != keys.size:
            raise RuntimeError("the state's dofs are not one per vertex and component")
        return dofs[np.argsort(keys, kind="stable")]

    def global_state(self, state: dict):
        """A local state (get_state) as global vectors in `order` on rank 0 (None elsewhere);
        collective."""
        full = self.par.gather_owned(state, self.ranges(), self.sizes())
        order = self.order()
        return None if full is None else {f: v[order[f]] for f, v in full.items()}

    def local_state(self, state: dict) -> dict:
        """This rank's part (for set_state) of global vectors in `order` (global_state's inverse)."""
        order, full = self.order(), {}
        for f, v in state.items():
            full[f] = np.empty_like(v)
            full[f][order[f]] = v
        return self.par.owned_part(full, self.ranges())
