"""How the `alefsi` command reports a failure: one line on stderr and an exit code, never a traceback
for a user's mistake.

    exit 2   bad input: a usage error (argparse, CLIError), a validated value out of range
             (InputError, raised only by validators, and the theory's ParameterError: both name the
             parameter), a file or folder that cannot be read or written (OSError: the file is
             named), a run folder that would be overwritten (RunExistsError)
    exit 1   a run that failed (reported by the command itself, details in its run.log), or any
             other exception: an internal error (a bug: one line saying so, the traceback in the
             run's run.log or with ALEFSI_TRACEBACK=1) -- never reported as the user's mistake
    exit 130 interrupted (Ctrl-C; 143: SIGTERM, e.g. a scheduler's time limit)
`OneLineParser` makes argparse's own errors one line too (the usage is one `--help` away).
"""
from __future__ import annotations

import argparse
import os
import sys

from alefsi.config import launcher
from alefsi.errors import CLIError, InputError, RunExistsError, RunLockedError
from theory.params import ParameterError

from .signals import Terminated, interrupted_code

__all__ = ["OneLineParser", "given", "report", "TRACEBACK_ENV", "USER_ERRORS", "interrupted_code"]

TRACEBACK_ENV = "ALEFSI_TRACEBACK"
USER_ERRORS = (InputError, ParameterError, RunExistsError, RunLockedError)   # exit 2: the user's


GIVEN = "_alefsi_given"         # the namespace's record of the flags given: dest -> option string
_SINGLE = (argparse._StoreAction, argparse._StoreConstAction, argparse.BooleanOptionalAction)
_ONCE = {}


def _once(cls):
    """cls, refusing a second occurrence of its flag (or of another spelling of the same one)."""
    if cls not in _ONCE:
        def __call__(self, parser, namespace, values, option_string=None):
            seen = namespace.__dict__.setdefault(GIVEN, {})
            if self.dest in seen:
                first = seen[self.dest]
                if first == option_string:
                    parser.error(f"{option_string} given twice: give it once (a flag takes one "
                                 f"value; a list is one value a,b,c)")
                parser.error(f"{first} and {option_string} both given: give one of them")
            seen[self.dest] = option_string
            cls.__call__(self, parser, namespace, values, option_string)
        _ONCE[cls] = type(f"Once{cls.__name__}", (cls,), {"__call__": __call__})
    return _ONCE[cls]


def given(args) -> dict:
    """dest -> the option string of every flag the user gave (not the defaults)."""
    return dict(getattr(args, GIVEN, {}) or {})


class OneLineParser(argparse.ArgumentParser):
    """argparse with a one-line error: 'alefsi simulate: error: ... (see alefsi simulate --help)',
    no prefix matching (`--gam` is not `--gamma`: a typo must not pick a flag), and a flag given
    twice is an error (`--Wo 2 --Wo 3` would silently take the last; also `--x` with `--no-x`):
    every flag of ours takes one value, a list is written a,b,c."""

    def __init__(self, *args, **kw):
        kw.setdefault("allow_abbrev", False)
        super().__init__(*args, **kw)

    def parse_known_args(self, args=None, namespace=None):
        for action in self._actions:          # those of its argument groups too
            if action.option_strings and isinstance(action, _SINGLE) and \
                    type(action) not in _ONCE.values():
                action.__class__ = _once(type(action))
        return super().parse_known_args(args, namespace)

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
    if isinstance(exc, KeyboardInterrupt):         # Ctrl-C, SIGTERM (alefsi.cli.signals)
        print(f"alefsi: interrupted{' (SIGTERM)' if isinstance(exc, Terminated) else ''}",
              file=sys.stderr)
        return interrupted_code(exc)
    if isinstance(exc, USER_ERRORS):
        if launcher.rank() == 0:
            print(f"alefsi: error: {exc}", file=sys.stderr)
        return 2
    if isinstance(exc, OSError):                   # e.g. a full disk: the file and what is kept
        if launcher.rank() == 0:
            kept = getattr(exc, "kept", None)
            print(f"alefsi: error: {_os_message(exc)}{f' ({kept})' if kept else ''}", file=sys.stderr)
        return 2
    print(f"alefsi: internal error (a bug, please report it with the output of `alefsi --version`): "
          f"{type(exc).__name__}: {exc}; set {TRACEBACK_ENV}=1 for the traceback", file=sys.stderr)
    return 1
