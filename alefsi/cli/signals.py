"""Signals: Ctrl-C (SIGINT) and SIGTERM (`kill`, a scheduler's time limit or preemption) stop a
command the same way at any moment: as an interruption (KeyboardInterrupt, so every `finally` and
`with` of the command runs: partial files are written, locks released, a run's checkpoint kept),
then one line and the exit code 128 + the signal (130 for Ctrl-C, 143 for SIGTERM).

A signal that arrives once the command is done, before Python shuts down, gives the same exit
code; during the shutdown itself (PETSc and MPI finalisation, ~0.5 s after a simulation) they are
ignored: everything the command wrote is complete by then, and a shutdown interrupted half-way
would print tracebacks of its own or die with no exit code of ours.
Standard library only: installed before the rest of the command is imported.
"""
from __future__ import annotations

import os
import signal
import sys

__all__ = ["Terminated", "install", "after_command", "interrupted_code"]


class Terminated(KeyboardInterrupt):
    """SIGTERM, handled as an interruption (its exit code 143)."""
    signum = signal.SIGTERM


def _on_sigterm(signum, frame):
    raise Terminated("SIGTERM")


def install() -> None:
    """SIGTERM raises Terminated in the main thread (SIGINT keeps Python's KeyboardInterrupt).
    PETSc is told to leave the signals alone (-no_signal_handler in PETSC_OPTIONS): dolfin
    removes PETSc's handlers after initialising it, which sets SIGTERM back to the default (the
    process would die by it, with no exit code of ours); the option changes nothing else."""
    opts = os.environ.get("PETSC_OPTIONS", "")
    if "-no_signal_handler" not in opts.split():
        os.environ["PETSC_OPTIONS"] = f"{opts} -no_signal_handler".strip()
    try:
        signal.signal(signal.SIGTERM, _on_sigterm)
        if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:    # e.g. started with nohup ... &
            return
        signal.signal(signal.SIGINT, signal.default_int_handler)
    except ValueError:                 # not the main thread (an embedding program): leave them
        pass


def interrupted_code(exc: BaseException) -> int:
    """128 + the signal that interrupted the command (130 for Ctrl-C)."""
    return 128 + int(getattr(exc, "signum", signal.SIGINT))


def after_command(code: int) -> int:
    """The command is done: the exit code, 128 + a signal that came meanwhile.  From now on
    SIGINT and SIGTERM are ignored (process-wide: any thread of PETSc, BLAS or MPI may be the one
    the kernel hands a signal to): Python's shutdown (PETSc and MPI finalisation, the C++
    destructors) is not interrupted half-way (it would print tracebacks, or die by the signal with
    no exit code of ours); a signal in that last moment, when every file the command wrote is
    complete, is dropped."""
    sigs = (signal.SIGINT, signal.SIGTERM)
    late = []

    def record(signum, frame):
        late.append(signum)
    try:
        try:
            for sig in sigs:
                if signal.getsignal(sig) is not signal.SIG_IGN:
                    signal.signal(sig, record)
        except KeyboardInterrupt as exc:       # arrived before the handlers were replaced
            late.append(int(getattr(exc, "signum", signal.SIGINT)))
        for sig in sigs:
            signal.signal(sig, signal.SIG_IGN)
    except ValueError:                         # not the main thread: leave the handlers alone
        return code
    if late:
        print("alefsi: interrupted (after the command had finished: its outputs are complete)",
              file=sys.stderr)
        return 128 + int(late[0])
    return code
