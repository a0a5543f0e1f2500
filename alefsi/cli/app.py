"""The `alefsi` command: `alefsi theory ...`, `simulate`, `sweep`, `figure`, `reproduce`, `compare`,
`archive`, `--version`.  Each sub-command's parser and handler live in their own module of
alefsi.cli; a failure becomes one line and an exit code here (alefsi.cli.exitcodes).

Heavy imports (dolfin) happen only inside the commands that need them; `alefsi theory ...` never
imports dolfin.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile

from alefsi.output.provenance import add_version_flag

from .compare import add_archive_parsers
from .exitcodes import OneLineParser, _mpi_rank, interrupted_code, report
from .inputs import discard_created, reset_created
from .reproduce import add_figure_parsers
from .simulate import add_simulate_parser
from .sweep import add_sweep_parser
from .theory import add_theory_parser

__all__ = ["main", "build_parser"]


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="alefsi", description=__doc__.splitlines()[0])
    add_version_flag(p)
    sub = p.add_subparsers(dest="cmd", metavar="COMMAND")
    sub.required = True
    add_theory_parser(sub)
    add_simulate_parser(sub)
    add_sweep_parser(sub)
    add_figure_parsers(sub)
    add_archive_parsers(sub)
    return p


def _writable_home() -> None:
    """The form compiler caches under $HOME/.cache; under `docker run --user UID` HOME may be read-only."""
    home = os.environ.get("HOME", "")
    if not home or not os.access(home, os.W_OK):
        new = os.path.join(tempfile.gettempdir(), f"alefsi-home-{os.getuid()}")
        os.makedirs(new, exist_ok=True)
        os.environ["HOME"] = new


def _mpi_ranks() -> int:
    """Ranks of the MPI job this process was started in (1 outside mpirun), from the launcher's
    environment (Open MPI, MPICH/Hydra), without initialising MPI."""
    for k in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE"):
        try:
            return max(1, int(os.environ[k]))
        except (KeyError, ValueError):
            pass
    return 1


def main(argv=None) -> int:
    if _mpi_ranks() > 1:
        return _main_mpi(argv)
    return _main(argv)


def _main_mpi(argv) -> int:
    """Under mpirun a rank that stops while the others wait in a collective would hang the job:
    any failure (an exception or a non-zero exit code on any rank) aborts every rank."""
    import traceback
    try:
        code = _main(argv)
    except SystemExit as exc:                  # argparse errors: the same on every rank
        code = exc.code if isinstance(exc.code, int) else 2
    except KeyboardInterrupt as exc:           # Ctrl-C, SIGTERM outside the command's own handling
        print("alefsi: interrupted", file=sys.stderr)
        code = interrupted_code(exc)
    except BaseException:
        traceback.print_exc()
        code = 1
    if code:
        from mpi4py import MPI
        sys.stderr.flush()
        sys.stdout.flush()
        MPI.COMM_WORLD.Abort(int(code))
    return 0


def _main(argv=None) -> int:
    _writable_home()
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:                  # argparse's errors (one line, exit 2), --help, --version
        return exc.code if isinstance(exc.code, int) else 2
    reset_created()
    try:
        code = int(args.func(args) or 0)
    except Exception as exc:           # one line and an exit code (alefsi.cli.exitcodes), no traceback
        code = report(exc)
    except KeyboardInterrupt as exc:
        code = report(exc)
    if code == 2 and _mpi_rank() == 0:  # a refused run leaves no folder of its own behind
        discard_created()
    return code


if __name__ == "__main__":
    sys.exit(main())
