"""Where the cases of a sweep run: in this process, or on a pool of spawned processes (`--jobs N`).

A sweep is split into groups, one per mesh (a gamma at the sweep's eps rule): a group runs in one
process, which builds its solver once and reuses it for the group's cases.  An executor runs the
groups and hands every finished row to `on_row(index, row)` in the calling process as it arrives
(rows of one group in order; groups in any order).  dolfin initialises MPI on import, so a pool never
forks after that: its processes are spawned.
"""
from __future__ import annotations

import multiprocessing as mp
import queue as _queue
from concurrent.futures import ProcessPoolExecutor

__all__ = ["run_local", "run_pool"]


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
