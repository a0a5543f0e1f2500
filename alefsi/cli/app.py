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

from alefsi.config import launcher
from alefsi.output.provenance import add_version_flag

from .compare import add_archive_parsers
from .exitcodes import OneLineParser, interrupted_code, report
from .inputs import NewFolders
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


CACHE_VARIABLES = ("DIJITSO_CACHE_DIR", "XDG_CACHE_HOME", "MPLCONFIGDIR")   # forms, meshes, matplotlib


def _writable_caches() -> None:
    """The form compiler (dijitso), the mesh cache (alefsi.fem.mesh) and matplotlib write under
    $HOME/.cache; under `docker run --user UID` HOME may be read-only: then each cache that the user
    has not placed explicitly goes under the temporary folder (its variable set, HOME untouched)."""
    home = os.environ.get("HOME", "")
    if home and os.access(home, os.W_OK):
        return
    base = os.path.join(tempfile.gettempdir(), f"alefsi-cache-{os.getuid()}")
    for var, sub in zip(CACHE_VARIABLES, ("dijitso", "", "matplotlib")):
        if not os.environ.get(var):
            os.makedirs(os.path.join(base, sub), exist_ok=True)
            os.environ[var] = os.path.join(base, sub)


def main(argv=None) -> int:
    if launcher.ranks() > 1:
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
    _writable_caches()
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:                  # argparse's errors (one line, exit 2), --help, --version
        return exc.code if isinstance(exc.code, int) else 2
    args.new_folders = NewFolders()            # the folders this command makes (output_dir)
    try:
        code = int(args.func(args) or 0)
    except Exception as exc:           # one line and an exit code (alefsi.cli.exitcodes), no traceback
        code = report(exc)
    except KeyboardInterrupt as exc:
        code = report(exc)
    if code == 2 and launcher.rank() == 0:  # a refused run leaves no folder of its own behind
        args.new_folders.discard()
    return code


if __name__ == "__main__":
    sys.exit(main())
