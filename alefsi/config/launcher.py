"""The MPI launcher's environment, read in one place and without initialising MPI: whether this
process was started by mpirun/mpiexec/srun (Open MPI, MPICH/Hydra, PMI), how many ranks the job has
and which one this is.  Used where MPI must not be initialised yet (the CLI's first lines, the
provenance's decision not to spawn git, the plan's rank count) and to hand a child process an
environment without the launcher's variables (a serial helper process)."""
from __future__ import annotations

import os

__all__ = ["ranks", "rank", "without_launcher"]

_SIZE = ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE")
_RANK = ("OMPI_COMM_WORLD_RANK", "PMI_RANK")
_PREFIXES = ("OMPI_", "PMIX_", "PMI_", "HYDRA_", "MPI_LOCALRANK")


def _first_int(names, default: int) -> int:
    for k in names:
        try:
            return int(os.environ[k])
        except (KeyError, ValueError):
            pass
    return default


def ranks() -> int:
    """Ranks of the MPI job this process was started in (1 outside one)."""
    return max(1, _first_int(_SIZE, 1))


def rank() -> int:
    """This process's rank in its MPI job (0 outside one)."""
    return _first_int(_RANK, 0)


def without_launcher(env=None) -> dict:
    """A copy of the environment without the launcher's variables (a child process that must run
    serially, outside the job)."""
    env = os.environ if env is None else env
    return {k: v for k, v in env.items() if not k.startswith(_PREFIXES)}
