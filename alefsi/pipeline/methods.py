"""The methods of the registry (alefsi.config.methods) behind one call: `run(method, case,
numerics, **kw)` checks the run (alefsi.config.validate.check_run: the same rules as the CLI),
supplies a time-domain run's initial state from another method when Numerics.init asks for one,
and calls the method's entry point.  The method modules import dolfin: they are imported here on
first use, so that `alefsi theory ...` and the figures of the theory never start it.
"""
from __future__ import annotations

import importlib

from alefsi.config.methods import METHODS, spec
from alefsi.config.validate import check_run
from alefsi.errors import CheckpointError
from alefsi.output.rundir import read_run_input

__all__ = ["METHODS", "run", "resume", "entry", "reusable", "load"]


def load(dotted: str):
    """The object a registry entry names ("module:name")."""
    module, name = dotted.split(":")
    return getattr(importlib.import_module(module), name)


def entry(method: str):
    """The run function of `method` (imports its module, and so dolfin)."""
    return load(spec(method).entry)


def _ranks(comm) -> int:
    import dolfin
    return dolfin.MPI.size(dolfin.MPI.comm_world if comm is None else comm)


def run(method: str, case, numerics, *, resume: bool = False, **kw):
    """One run of `method` -> RunResult: check_run (InputError for a combination the method cannot
    honour, before anything is written), then its entry point.  A time-domain run with init =
    another method's name starts from that method's periodic state (its registry `state`)."""
    check_run(case, numerics, method, ranks=_ranks(kw.get("comm")), resume=resume)
    m = spec(method)
    if m.resume:
        kw["resume"] = resume
    if method == "time" and numerics.init in METHODS and not resume:
        kw["initial"] = load(spec(numerics.init).state)
    return load(m.entry)(case, numerics, **kw)


def resume(run_dir, **kw):
    """Continue the killed run in run_dir from its checkpoint, with the inputs of its run.json
    (CheckpointError when its method has no checkpoints)."""
    case, num, method = read_run_input(run_dir)
    if not spec(method).resume:
        raise CheckpointError(f"{run_dir} holds a {method} run: it has no time steps to resume (run "
                              f"it again)")
    return run(method, case, num, out=run_dir, resume=True, **kw)


def reusable(method: str, case, numerics, previous=None, comm=None):
    """The per-mesh object of `method` that later cases on the same mesh reuse (its compiled forms,
    spaces and sampling operators; registry `problem`): `previous` when it has the mesh of `case`,
    else a new one; None for a method without one (the time domain: a run builds its own)."""
    dotted = spec(method).problem
    if dotted is None:
        return None
    if previous is not None and previous.same_mesh(case):
        return previous
    return load(dotted)(case, numerics, comm=comm)
