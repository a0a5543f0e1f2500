"""One run writer for every method: run.json when the run starts, run.log as it goes, and at the end
series.npz, snapshot_T0.npz and summary.json (last: its presence marks a complete run), the summary
built by alefsi.output.summary with provenance, SI units and the RMSEs against the theory.

Under MPI only the root rank writes and prints (root=False: a writer that writes nothing and logs
nothing); every rank builds the same summary.  out=None: nothing is written, the log goes to the
terminal unless quiet.
"""
from __future__ import annotations

from pathlib import Path

from .rundir import CHECKPOINT, RunDir, run_key, write_run_input
from .summary import build_summary

__all__ = ["RunWriter"]


class RunWriter:
    """The run folder of one run (module docstring)."""

    def __init__(self, out, case, numerics, method: str = "time", *, quiet: bool = False,
                 root: bool = True, compare: bool = True, theory: str = "paper"):
        self.case, self.numerics, self.method = case, numerics, method
        self.out = Path(out) if out is not None else None        # every rank
        self.rd = RunDir(out, quiet=quiet) if out is not None and root else None
        self.quiet = quiet or not root
        self.compare, self.theory = compare, theory
        self.key = run_key(case, numerics, method)
        self.before_log = None           # called before a line is printed (a progress bar clears)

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

    def start(self, resume: bool = False) -> None:
        """A new run: remove what an earlier run left in the folder (it must not look like this
        run's) and write run.json.  A resumed run keeps both."""
        if self.rd is None or resume:
            return
        for name in self.rd.remove_outputs():
            self.log(f"[alefsi] removed {name} of an earlier run in {self.rd.path}")
        write_run_input(self.rd.path, self.case, self.numerics, self.method)

    def summary(self, result, *, mesh: dict, steps: int, warnings: list, wall_time_s: float,
                setup_time_s: float, extras: dict) -> dict:
        """The run's summary.json (alefsi.output.summary), also set as result.summary."""
        result.summary = build_summary(result, method=self.method, case=self.case,
                                       numerics=self.numerics, key=self.key, mesh=mesh, steps=steps,
                                       warnings=warnings, wall_time_s=wall_time_s,
                                       setup_time_s=setup_time_s, extras=extras,
                                       compare=self.compare, theory=self.theory, log=self.log)
        return result.summary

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
