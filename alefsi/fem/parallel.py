"""MPI helpers (dolfin's communicator is an mpi4py communicator).  Serial runs take the short paths.

A run under `mpirun -n N` distributes the mesh (dolfin/PETSc); every rank holds its own cells, the
reduced outputs (sampling stations, det F, residual norms) are summed/minimised over ranks, and only
rank 0 writes files and prints.
"""
from __future__ import annotations

import numpy as np


__all__ = ["Par"]


class Par:
    """Rank/size and the few collective operations the solver needs."""

    def __init__(self, comm):
        self.comm = comm
        self.rank = comm.Get_rank()
        self.size = comm.Get_size()

    @property
    def serial(self) -> bool:
        return self.size == 1

    @property
    def root(self) -> bool:
        return self.rank == 0

    def sum(self, a):
        if self.serial:
            return a
        from mpi4py import MPI
        a = np.ascontiguousarray(a, dtype=float)
        out = np.empty_like(a)
        self.comm.Allreduce(a, out, op=MPI.SUM)
        return out

    def min(self, x: float) -> float:
        if self.serial:
            return x
        from mpi4py import MPI
        return self.comm.allreduce(x, op=MPI.MIN)

    def min_array(self, a):
        if self.serial:
            return a
        from mpi4py import MPI
        a = np.ascontiguousarray(a)
        out = np.empty_like(a)
        self.comm.Allreduce(a, out, op=MPI.MIN)
        return out

    def isum(self, n: int) -> int:
        return int(n) if self.serial else int(self.comm.allreduce(int(n)))

    def allgather_concat(self, a):
        if self.serial:
            return np.asarray(a)
        return np.concatenate([np.asarray(x) for x in self.comm.allgather(np.asarray(a))])

    def gather_owned(self, arrays: dict, ranges: dict, sizes: dict):
        """Global vectors on rank 0 (None elsewhere) from each rank's owned part; ranges[k] = the
        rank's (first, last + 1) global index of arrays[k], sizes[k] the global length."""
        if self.serial:
            return arrays
        parts = self.comm.gather({k: (ranges[k], arrays[k]) for k in arrays}, root=0)
        if not self.root:
            return None
        out = {k: np.empty(sizes[k]) for k in arrays}
        for part in parts:
            for k, ((a, b), v) in part.items():
                out[k][a:b] = v
        return out

    def owned_part(self, arrays: dict, ranges: dict) -> dict:
        """Each rank's owned slice of global vectors (inverse of gather_owned)."""
        if self.serial:
            return arrays
        return {k: np.asarray(arrays[k])[ranges[k][0]:ranges[k][1]] for k in ranges}

    def local_values(self, function):
        """Values of every local dof (owned and ghost) of a dolfin Function, in local numbering."""
        vec = function.vector()
        if self.serial:
            return vec.get_local()
        l2g = function.function_space().dofmap().tabulate_local_to_global_dofs()
        return vec.gather(l2g.astype(np.intc))
