"""How the `alefsi` command reports a failure: one line on stderr and an exit code, never a traceback
for a user's mistake.

    exit 2   bad input: a usage error (argparse, CLIError), a validated value out of range
             (InputError, raised only by validators, and the theory's ParameterError: both name the
             parameter), a file or folder that cannot be read or written (OSError: the file is
             named), a run folder that would be overwritten (RunExistsError)
    exit 1   a run that failed (reported by the command itself, details in its run.log), or any
             other exception: an internal error (a bug: one line saying so, the traceback in the
             run's run.log or with ALEFSI_TRACEBACK=1) -- never reported as the user's mistake
    exit 130 interrupted (Ctrl-C)
`OneLineParser` makes argparse's own errors one line too (the usage is one `--help` away).
"""
from __future__ import annotations

import argparse
import os
import sys

from alefsi.config import launcher
from alefsi.errors import CLIError, InputError, RunExistsError, RunLockedError
from theory.params import ParameterError

__all__ = ["OneLineParser", "report", "TRACEBACK_ENV", "USER_ERRORS"]

TRACEBACK_ENV = "ALEFSI_TRACEBACK"
USER_ERRORS = (InputError, ParameterError, RunExistsError, RunLockedError)   # exit 2: the user's


class OneLineParser(argparse.ArgumentParser):
    """argparse with a one-line error: 'alefsi simulate: error: ... (see alefsi simulate --help)',
    and no prefix matching (`--gam` is not `--gamma`: a typo must not pick a flag)."""

    def __init__(self, *args, **kw):
        kw.setdefault("allow_abbrev", False)
        super().__init__(*args, **kw)

    def error(self, message):
        if launcher.rank() == 0:                   # under MPI every rank parses: one prints
            self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")
        self.exit(2)


def _os_message(exc: OSError) -> str:
    name = exc.filename if exc.filename is not None else ""
    other = f" -> {exc.filename2}" if getattr(exc, "filename2", None) else ""
    why = exc.strerror or str(exc)
    return f"{name}{other}: {why}" if name else why


def report(exc: BaseException) -> int:
    """Print one line for `exc` and return the exit code (re-raises SystemExit).  Under MPI a user's
    error (every rank meets the same one) is printed by rank 0 only; a failure by the rank it hit."""
    if isinstance(exc, SystemExit):
        raise exc
    if os.environ.get(TRACEBACK_ENV) and not isinstance(exc, (CLIError, KeyboardInterrupt)):
        raise exc
    if isinstance(exc, BrokenPipeError):           # e.g. `alefsi ... | head`
        try:
            sys.stderr.close()
        except OSError:
            pass
        return 0
    if isinstance(exc, KeyboardInterrupt):
        print("alefsi: interrupted", file=sys.stderr)
        return 130
    if isinstance(exc, USER_ERRORS):
        if launcher.rank() == 0:
            print(f"alefsi: error: {exc}", file=sys.stderr)
        return 2
    if isinstance(exc, OSError):
        if launcher.rank() == 0:
            print(f"alefsi: error: {_os_message(exc)}", file=sys.stderr)
        return 2
    print(f"alefsi: internal error (a bug, please report it with the output of `alefsi --version`): "
          f"{type(exc).__name__}: {exc}; set {TRACEBACK_ENV}=1 for the traceback", file=sys.stderr)
    return 1
