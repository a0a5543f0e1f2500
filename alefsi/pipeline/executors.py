"""Where the cases of a sweep run: in this process, on a pool of spawned processes (`--jobs N`), or
on the ranks of an MPI job (`mpiexec -n N ... --engine mpi`: rank 0 schedules, N - 1 ranks compute,
on a cluster across nodes).

A sweep is split into groups, one per mesh (a gamma at the sweep's eps rule): a group runs in one
process, which builds its solver once and reuses it for the group's cases.  An executor runs the
groups and hands every finished row to `on_row(index, row)` in the calling process as it arrives
(local and pool: row by row; MPI: a group's rows when it is done; groups in any order).  dolfin
initialises MPI on import, so a pool never forks after that: its processes are spawned.  Under MPI
every dolfin object of a case lives on the computing rank's MPI.comm_self (the group's spec says
comm="self"), and the engine is mpi4py.futures (MPICommExecutor), part of mpi4py: no service of our
own.
"""
from __future__ import annotations

import multiprocessing as mp
import queue as _queue
from concurrent.futures import ProcessPoolExecutor

from alefsi.errors import InputError

__all__ = ["run_local", "run_pool", "run_mpi", "mpi_root", "ENGINES", "MPI_BACKOFF_S"]

ENGINES = ("local", "mpi")


def run_local(groups, work, on_row) -> None:
    """Every group in this process: work(group, on_row)."""
    for g in groups:
        work(g, on_row)


def _worker(work, group, q) -> int:
    """A group in a pool process; every row goes to the queue as it is done."""
    n = [0]

    def put(index, row):
        q.put((index, row))
        n[0] += 1
    work(group, put)
    return n[0]


def run_pool(groups, work, on_row, jobs: int) -> None:
    """The groups on `jobs` spawned processes (work must be a top-level function); rows collected
    from a queue as they finish, a worker's failure raised here."""
    ctx = mp.get_context("spawn")
    expected = sum(len(g.cases) for g in groups)
    got = 0
    with ctx.Manager() as manager, ProcessPoolExecutor(max_workers=min(jobs, len(groups)),
                                                       mp_context=ctx) as pool:
        q = manager.Queue()
        futs = [pool.submit(_worker, work, g, q) for g in groups]
        while got < expected:
            try:
                index, row = q.get(timeout=0.5)
            except _queue.Empty:
                for f in futs:
                    if f.done() and f.exception() is not None:
                        raise f.exception()
                if all(f.done() for f in futs) and q.empty():
                    raise RuntimeError(f"sweep workers ended after {got} of {expected} cases")
                continue
            got += 1
            on_row(index, row)


def _collect(work, group) -> list:
    """A group on an MPI worker rank: its rows, returned together."""
    rows = []
    work(group, lambda index, row: rows.append((index, row)))
    return rows


MPI_BACKOFF_S = 0.02       # the longest an idle rank sleeps between two looks for a message


def _petsc_on_self(MPI) -> None:
    """PETSc on this rank alone (PETSC_COMM_WORLD = MPI.COMM_SELF): its initialisation and its
    clean-up at exit are then no collective of the whole job, so the scheduler rank never needs
    PETSc, nor dolfin (whose import alone costs it a second of a core the workers share)."""
    import petsc4py
    petsc4py.init(comm=MPI.COMM_SELF)
    from petsc4py import PETSc  # noqa: F401   (initialises PETSc on COMM_SELF)
    import dolfin
    dolfin.cpp.common.SubSystemsManager.init_petsc()       # PETSc is up already: dolfin leaves it


def mpi_root(body):
    """Run `body(pool)` on rank 0 of MPI.COMM_WORLD with the job's other ranks as workers
    (mpi4py.futures.MPICommExecutor); the workers serve tasks until rank 0 is done and then return
    None (rank 0 returns body's value).  Every rank of the job must call it.

    Rank 0 only schedules and writes: it imports neither dolfin nor PETSc (each worker runs PETSc
    on its own MPI.COMM_SELF), and while it waits for results it sleeps (mpi4py.futures' backoff,
    up to MPI_BACKOFF_S between two looks, as do idle workers), so on a machine with as many
    cores as workers it takes next to nothing from them."""
    import sys
    from mpi4py import MPI
    from mpi4py.futures import MPICommExecutor
    comm = MPI.COMM_WORLD
    if comm.Get_size() < 2:
        raise InputError("--engine mpi needs at least 2 MPI ranks (1 schedules, the others compute): "
                         "start it with mpiexec -n N")
    # PETSc started already on some rank (a caller imported petsc4py first): it is then a
    # collective of the whole job, and every rank must take part, as it must in its clean-up
    started = comm.allreduce("petsc4py.PETSc" in sys.modules, op=MPI.LOR)
    if started:
        import dolfin
        dolfin.cpp.common.SubSystemsManager.init_petsc()
        from petsc4py import PETSc  # noqa: F401
    elif comm.Get_rank() != 0:
        _petsc_on_self(MPI)
    with MPICommExecutor(comm, root=0, backoff=MPI_BACKOFF_S) as pool:
        if pool is None:
            return None
        return body(pool)


def run_mpi(groups, work, on_row, pool) -> None:
    """The groups on an MPICommExecutor `pool` (see mpi_root); a group's rows reach on_row when the
    group is done, groups in the order they finish."""
    from concurrent.futures import as_completed
    futs = [pool.submit(_collect, work, g) for g in groups]
    for f in as_completed(futs):
        for index, row in f.result():
            on_row(index, row)
