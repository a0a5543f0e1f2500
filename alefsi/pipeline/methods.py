"""The methods a run can use, by name, behind one call: `run(method, case, numerics, **kw)`.

    time              the time domain (alefsi.timedomain.loop.simulate): the paper's model, stepped
    perturbation      the O(beta) perturbation FEM (alefsi.perturbation.run.simulate_perturbation)
    harmonic-balance  the periodic state at finite amplitude (alefsi.periodic.run)
Each returns an alefsi.output.results.RunResult whose summary has the same core keys
(alefsi.output.summary).  The method modules import dolfin: they are imported here on first use, so
that `alefsi theory ...` and the figures of the theory never start it.  A new method plugs in here.
"""
from __future__ import annotations

from alefsi.errors import InputError

__all__ = ["METHODS", "run", "entry", "reusable"]

METHODS = {
    "time": "time stepping (the paper's model)",
    "perturbation": "the O(beta) perturbation FEM: periodic primary state and streaming mean, no steps",
    "harmonic-balance": "the periodic state at finite amplitude by harmonic balance (--harmonics K)",
}


def entry(method: str):
    """The run function of `method` (imports its module, and so dolfin)."""
    if method == "time":
        from alefsi.timedomain.loop import simulate
        return simulate
    if method == "perturbation":
        from alefsi.perturbation.run import simulate_perturbation
        return simulate_perturbation
    if method == "harmonic-balance":
        from alefsi.periodic.run import simulate_harmonic_balance
        return simulate_harmonic_balance
    raise InputError(f"method must be one of {sorted(METHODS)} (got {method!r})")


def run(method: str, case, numerics, **kw):
    """One run of `method`: entry(method)(case, numerics, **kw) -> RunResult."""
    return entry(method)(case, numerics, **kw)


def reusable(method: str, case, numerics, previous=None, comm=None):
    """A solver of `method` that later cases on the same mesh reuse (its compiled forms, spaces and
    sampling operators): `previous` when it has the mesh of `case`, else a new one; None for the time
    domain (a run builds its own)."""
    if method in ("perturbation", "harmonic-balance"):
        from alefsi.fem.monolithic import MonolithicProblem
        if previous is not None and previous.same_mesh(case):
            return previous
        return MonolithicProblem(case, numerics, comm=comm)
    return None
