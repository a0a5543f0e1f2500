"""The package's exceptions, in one leaf module (imports nothing of alefsi).

    InputError       a user's input that is invalid (raised only by validators; the message names
                     the parameter and its allowed range): the CLI prints one line, exit 2
    CLIError         a usage error of a flag (an InputError)
    NewtonError      a Newton solve that failed (non-finite residual, no convergence), with its history
    SolverError      a failed time step: reason, step, time and the coupling residual history
    CheckpointError  run.json / checkpoint.npz that cannot be used to resume (an InputError)
    RunExistsError   a run folder that holds a finished run or a resumable checkpoint (no overwrite)
    RunLockedError   a folder that another live process is writing (its pid in the message)
"""
from __future__ import annotations

__all__ = ["InputError", "CLIError", "NewtonError", "SolverError", "CheckpointError", "RunExistsError",
           "RunLockedError", "format_history"]


def format_history(history) -> str:
    return ", ".join(f"{r:.3e}" for r in history)


class InputError(ValueError):
    """A user's input outside what the model accepts (the message names it and the allowed range).

    Only validators raise it; any other exception of a run is a failure or a bug (exit 1), never
    reported as the user's mistake."""


class CLIError(InputError):
    """A usage error of the command line: printed as one line, exit code 2."""


class NewtonError(RuntimeError):
    """A Newton solve that failed; `reason` without the history, `history` the residual norms."""

    def __init__(self, reason, history=()):
        self.reason = str(reason)
        self.history = list(history)
        msg = self.reason
        if self.history:
            msg += f"; residual history [{format_history(self.history)}]"
        super().__init__(msg)


class SolverError(RuntimeError):
    """Newton or coupling failure, with the step, time and residual history of the failing step.

    `reason` is the message without the step/time/history suffix (for messages that quote it)."""

    def __init__(self, reason, step=None, time=None, history=None):
        self.reason = str(reason)
        self.step, self.time, self.history = step, time, list(history or [])
        super().__init__(f"{self.reason} (step {step}, t = {time}, residual history "
                         f"[{format_history(self.history)}])")


class CheckpointError(InputError):
    """A checkpoint or run.json that cannot be used to resume (missing, other inputs, corrupt)."""


class RunExistsError(InputError, FileExistsError):
    """A new run into a folder that holds a finished run (summary.json) or a resumable checkpoint,
    without overwrite: nothing a user made is replaced unless asked (a user's input: the CLI exits
    with 2)."""


class RunLockedError(RuntimeError):
    """A run, sweep or cache folder that a live process is writing (alefsi.output.lock): a second
    writer or a --resume is refused with that process's pid (the CLI exits with 2)."""
