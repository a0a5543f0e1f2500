"""One run writer for every method: run.json when the run starts, run.log as it goes, and at the end
series.npz, snapshot_T0.npz and summary.json (last: its presence marks a complete run), the summary
built by alefsi.output.summary with provenance, SI units and the RMSEs against the theory.

Under MPI only the root rank writes and prints (root=False: a writer that writes nothing and logs
nothing); every rank builds the same summary.  out=None: nothing is written, the log goes to the
terminal unless quiet.
"""
from __future__ import annotations

import sys
from pathlib import Path

from alefsi.config.validate import pre_run_checks, verdict
from alefsi.errors import InputError

from .lock import FolderLock
from .rundir import CHECKPOINT, RunDir, run_key, write_run_input
from .summary import build_summary
from .validity import check_finite, result_checks

__all__ = ["RunWriter"]


class RunWriter:
    """The run folder of one run (module docstring)."""

    def __init__(self, out, case, numerics, method: str, *, quiet: bool = False,
                 root: bool = True, compare: bool = True, theory: str = "paper"):
        self.case, self.numerics, self.method = case, numerics, method
        self.out = Path(out) if out is not None else None        # every rank
        self.writes = out is not None and root
        self.rd = None                    # the folder, opened by start() once the lock is held
        self.lock = FolderLock(self.out, "run folder") if self.writes else None
        self.quiet = quiet or not root
        self.compare, self.theory = compare, theory
        self.key = run_key(case, numerics, method)
        self.before_log = None           # called before a line is printed (a progress bar clears)
        self.checks = []                 # alefsi.config.validate.Check of this run, in order

    @property
    def path(self):
        """The run folder on the writing rank (None elsewhere and without a folder)."""
        return self.rd.path if self.rd is not None else None

    def log(self, msg: str) -> None:
        if self.before_log is not None:
            self.before_log()
        if self.rd is not None:
            self.rd.log(msg)
        elif not self.quiet:
            print(msg, flush=True)

    def warn(self, msg: str) -> None:
        """A warning: in run.log, and on stderr (unless quiet: a sweep's cases; the caller then
        reports them) -- never on stdout, where the progress goes."""
        if self.before_log is not None:
            self.before_log()
        if self.rd is not None:
            self.rd.log_only(f"[alefsi] warning: {msg}")
        if not self.quiet:
            print(f"alefsi: warning: {msg}", file=sys.stderr, flush=True)

    def start(self, resume: bool = False) -> None:
        """The pre-run checks (InputError for a case the model cannot take), then: lock the folder
        (RunLockedError while another live process writes it), open run.log, warn about the
        checks; a new run then removes what an earlier run left there (it must not look like this
        run's) and writes run.json.  A resumed run keeps both."""
        self.pre_run_checks()
        if self.writes:
            self.lock.acquire()
            self.rd = RunDir(self.out, quiet=self.quiet)
        for c in self.checks:
            self.warn(c.message)
        if not self.writes or resume:
            return
        for name in self.rd.remove_outputs():
            self.log(f"[alefsi] removed {name} of an earlier run in {self.rd.path}")
        write_run_input(self.rd.path, self.case, self.numerics, self.method)

    def pre_run_checks(self) -> list:
        """The checks made before any mesh (alefsi.config.validate); a case the model cannot take
        ("failed": beta >= 1) is refused (InputError) before anything is written.  start() warns
        about the others."""
        checks = pre_run_checks(self.case, self.numerics)
        failed = [c for c in checks if c.severity == "failed"]
        if failed:
            raise InputError(failed[0].message)
        self.checks = list(checks)
        return self.checks

    def add_check(self, check) -> None:
        """A check the method made as it ran (e.g. not periodic), warned about now."""
        self.checks.append(check)
        self.warn(check.message)

    def summary(self, result, *, mesh: dict, steps: int, wall_time_s: float, setup_time_s: float,
                extras: dict, backflow_P1=None) -> dict:
        """The run's summary.json (alefsi.output.summary), also set as result.summary: a result with
        NaN/Inf is a failed run (NonFiniteResult); the checks of the result (alefsi.output.validity)
        join the run's, their messages in "warnings", the verdict in "validity"."""
        check_finite(result)
        s = build_summary(result, method=self.method, case=self.case, numerics=self.numerics,
                          key=self.key, mesh=mesh, steps=steps, warnings=[], wall_time_s=wall_time_s,
                          setup_time_s=setup_time_s, extras=extras, compare=self.compare,
                          theory=self.theory, log=self.log)
        for c in result_checks(self.method, self.case, result, s.get("rmse", {}), backflow_P1):
            self.add_check(c)
        s["warnings"] = list(dict.fromkeys(c.message for c in self.checks))
        s["validity"] = verdict(self.checks)
        result.summary = s
        return s

    def finish(self, result, *, series: dict, snapshot) -> None:
        """series.npz, snapshot_T0.npz, then summary.json (last); the checkpoint goes.  snapshot: the
        vertex fields, or a function that makes them (called only when there is a folder)."""
        if self.rd is None:
            return
        self.rd.write_series(**series)
        self.rd.write_snapshot(**(snapshot() if callable(snapshot) else snapshot))
        self.rd.write_summary(result.summary)
        result.run_dir = self.rd.path
        ckp = self.rd.path / CHECKPOINT
        if ckp.exists():
            ckp.unlink()

    def fail(self, exc: BaseException) -> None:
        if self.rd is not None:
            self.rd.log_failure(exc)

    def close(self) -> None:
        if self.rd is not None:
            self.rd.close()
        if self.lock is not None:
            self.lock.release()

    def __enter__(self) -> "RunWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        """`with RunWriter(...) as writer:` a failure (any exception, Ctrl-C too) is logged to
        run.log, then the folder is closed and unlocked; the exception goes on."""
        try:
            if exc is not None:
                self.fail(exc)
        finally:
            self.close()
        return False
