"""One run writer for every method: run.json when the run starts, run.log as it goes, and at the end
series.npz, snapshot_T0.npz and summary.json (last: its presence marks a complete run), the summary
built by alefsi.output.summary with provenance, SI units and the RMSEs against the theory; and, for a
method that has them, the files it writes on the way (full fields at phases, checkpoints, a failed
run's partial series, the published layout's per-step files), each through this writer.

The writer owns the folder's rule, under its lock (alefsi.output.lock), so no method writes one of
its own: a folder that holds a finished run (summary.json) or a resumable checkpoint is refused
(RunExistsError) unless overwrite=True; then the new run is built beside it, in DIR/.overwrite/, and
replaces the old run's files only when it has finished (`commit`, signals held off for the few
renames it takes): an --overwrite run that is interrupted or fails leaves the finished run as it was
(its own log is kept as DIR/run.log.unfinished).  A resumed run continues in DIR itself.

Under MPI only the root rank writes and prints (root=False: a writer that writes nothing and logs
nothing); every rank builds the same summary.  out=None: nothing is written, the log goes to the
terminal unless quiet.
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import sys
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from alefsi.config.validate import pre_run_checks, verdict
from alefsi.errors import InputError, RunExistsError

from .lock import FolderLock
from .rundir import (
    CHECKPOINT,
    LOG,
    OUTPUTS,
    PERIODIC_STATE,
    RUN_INPUT,
    SUMMARY,
    RunDir,
    checkpoint_step,
    run_key,
    write_npz_atomic,
    write_run_input,
)
from .summary import build_summary
from .validity import check_finite, result_checks

__all__ = ["RunWriter", "STAGE"]

STAGE = ".overwrite"                  # DIR/.overwrite: an --overwrite run until it has finished
UNFINISHED_STATE = "periodic_state.unfinished.npz"   # a failed --overwrite run's periodic state


@contextmanager
def _signals_held():
    """SIGINT/SIGTERM held off (delivered afterwards) while a few renames run: a signal at any
    moment leaves either the old run or the new one, never a mixture."""
    sigs = {signal.SIGINT, signal.SIGTERM}
    try:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    except (ValueError, OSError):              # not the main thread: nothing to hold off
        old = None
    try:
        yield
    finally:
        if old is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)


class RunWriter:
    """The run folder of one run (module docstring)."""

    def __init__(self, out, case, numerics, method: str, *, quiet: bool = False,
                 root: bool = True, compare: bool = True, theory: str = "paper",
                 overwrite: bool = False, resume: bool = False):
        self.case, self.numerics, self.method = case, numerics, method
        self.out = Path(out) if out is not None else None        # every rank
        self.writes = out is not None and root
        self.overwrite, self.resume = overwrite, resume
        self.rd = None                    # the folder written, opened by start() under the lock
        self.staged = False               # rd is DIR/.overwrite (replaces DIR's run at commit)
        self.lock = FolderLock(self.out, "run folder") if self.writes else None
        self.quiet = quiet or not root
        self.compare, self.theory = compare, theory
        self.key = run_key(case, numerics, method)
        self.before_log = None           # called before a line is printed (a progress bar clears)
        self.checks = []                 # alefsi.config.validate.Check of this run, in order

    @property
    def path(self):
        """The folder being written on the writing rank (DIR, or DIR/.overwrite until the run has
        finished; None elsewhere and without a folder)."""
        return self.rd.path if self.rd is not None else None

    def log(self, msg: str) -> None:
        if self.before_log is not None:
            self.before_log()
        if self.rd is not None:
            self.rd.log(msg)
        elif not self.quiet:
            print(msg, flush=True)

    def progress(self, msg: str) -> None:
        """A progress line of a long solve (harmonic balance's Newton and continuation steps): in
        run.log, and on stderr unless quiet -- stdout keeps the result (`simulate --json`)."""
        if self.before_log is not None:
            self.before_log()
        if self.rd is not None:
            self.rd.log_only(msg)
        if not self.quiet:
            print(msg, file=sys.stderr, flush=True)

    def note(self, msg: str) -> None:
        """Lines in run.log only (e.g. a failed solve's whole history; the terminal gets its short
        story from the exception); nothing without a folder."""
        if self.rd is not None:
            self.rd.log_only(msg)

    def warn(self, msg: str) -> None:
        """A warning: in run.log, and on stderr (unless quiet: a sweep's cases; the caller then
        reports them) -- never on stdout, where the progress goes."""
        if self.before_log is not None:
            self.before_log()
        if self.rd is not None:
            self.rd.log_only(f"[alefsi] warning: {msg}")
        if not self.quiet:
            print(f"alefsi: warning: {msg}", file=sys.stderr, flush=True)

    def start(self) -> None:
        """The pre-run checks (InputError for a case the model cannot take), then: lock the folder
        (RunLockedError while another live process writes it), refuse a folder holding a finished run
        or a checkpoint unless overwrite (module docstring), open run.log, warn about the checks and
        write run.json.  A new run in a folder without a finished run removes what an earlier,
        unfinished run left there (it must not look like this run's); a resumed run keeps it all."""
        self.pre_run_checks()
        if self.writes:
            self.lock.acquire()
            try:
                self.rd = self._open()
            except BaseException:
                self.lock.release()
                raise
        for c in self.checks:
            self.warn(c.message)
        if not self.writes or self.resume:
            return
        if not self.staged:
            for name in self.rd.remove_outputs():
                self.log(f"[alefsi] removed {name} of an earlier run in {self.rd.path}")
        write_run_input(self.rd.path, self.case, self.numerics, self.method)

    def _open(self) -> RunDir:
        d = self.out
        finished, step = (d / SUMMARY).is_file(), checkpoint_step(d) if (d / CHECKPOINT).is_file() else None
        if self.resume or not (finished or (d / CHECKPOINT).is_file()):
            return RunDir(d, quiet=self.quiet)
        if not self.overwrite:
            if finished:
                raise RunExistsError(f"{d} holds a finished run ({SUMMARY}): choose another --out, "
                                     f"or give --overwrite to replace it")
            at = f" at step {step}" if step is not None else ""
            raise RunExistsError(f"{d} holds a resumable checkpoint{at}: continue it with `alefsi "
                                 f"simulate --resume {d}`, or give --overwrite to start again")
        stage = d / STAGE
        if stage.exists():                       # an earlier --overwrite run that did not finish
            shutil.rmtree(stage)
        self.staged = True
        rd = RunDir(stage, quiet=self.quiet)
        rd.log_only(f"[alefsi] --overwrite: this run is built in {stage} and replaces the run in {d} "
                    f"only when it has finished")
        return rd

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

    # ------------------------------------------------------------------ files on the way
    def resumed_from(self, step: int) -> None:
        """A resumed run: its fields go to a new XDMF file; half-written temp files of the killed
        run are removed."""
        if self.rd is not None:
            self.rd.fields_name = f"fields_resumed_step{step}.xdmf"
            for tmp in self.rd.path.glob(".*.tmp"):
                tmp.unlink()

    def write_fields(self, t: float, functions) -> None:
        """Full fields at time t (XDMF; nothing without a folder)."""
        if self.rd is not None:
            self.rd.write_fields(t, functions)

    def write_periodic_fields(self, state_at, mean, deformed) -> list:
        """A periodic state's full fields at each phase T of numerics.xdmf_phases and its cycle mean
        (fields_T<T>.xdmf, fields_mean.xdmf: velocity, pressure, displacement on the mesh moved by
        that state's displacement; time = T), for the frequency-domain methods.  state_at(T): the
        dof vector at phase T; mean: the cycle mean's; deformed(x): its fields on the moved mesh."""
        if self.rd is None or not self.numerics.xdmf_phases:
            return []
        files = [self.rd.write_fields_checkpoint(f"fields_T{T:.4f}", deformed(state_at(T)), T)
                 for T in self.numerics.xdmf_phases]
        files.append(self.rd.write_fields_checkpoint("fields_mean", deformed(mean), 0.0))
        self.log(f"[alefsi] fields at T = {', '.join(f'{T:.4f}' for T in self.numerics.xdmf_phases)} "
                 f"and the cycle mean: {', '.join(f.name for f in files)}")
        return files

    def write_periodic_state(self, W, T, meta: dict):
        """periodic_state.npz, atomically: a frequency-domain method's converged phases W (N, n) at
        the phases T and what they are (meta: K, the amplitude reached, the case, the mesh sizes;
        alefsi.output.rundir.read_periodic_state reads it back).  The path it will have once the
        run has ended (an --overwrite run's in DIR when it finishes, else kept beside its log as
        periodic_state.unfinished.npz); None without a folder."""
        if self.rd is None:
            return None
        write_npz_atomic(self.rd.path / PERIODIC_STATE, W=np.asarray(W, dtype=float),
                         T=np.asarray(T, dtype=float), meta=np.array(json.dumps(meta, default=float)))
        return self.out / (UNFINISHED_STATE if self.staged else PERIODIC_STATE)

    def write_partial(self, **series) -> None:
        """The series of a run that failed (series.npz without summary.json: not a finished run)."""
        if self.rd is not None:
            self.rd.write_series(**series)

    def checkpoint(self, save) -> Path:
        """save(folder) writes the checkpoint into the folder being written; its path (None without
        a folder)."""
        return save(self.rd.path) if self.rd is not None else None

    @property
    def resumable(self) -> bool:
        """Whether a checkpoint written now stays to be resumed (not in an --overwrite stage)."""
        return self.rd is not None and not self.staged

    # ------------------------------------------------------------------ the end
    def finish(self, result, *, series: dict, snapshot) -> None:
        """series.npz, snapshot_T0.npz, then summary.json (last); the checkpoint goes; an --overwrite
        run then replaces the old one (commit).  snapshot: the vertex fields, or a function that
        makes them (called only when there is a folder)."""
        if self.rd is None:
            return
        self.rd.write_series(**series)
        self.rd.write_snapshot(**(snapshot() if callable(snapshot) else snapshot))
        self.rd.write_summary(result.summary)
        ckp = self.rd.path / CHECKPOINT
        if ckp.exists():
            ckp.unlink()
        if self.staged:
            self._commit()
        result.run_dir = self.out

    def _commit(self) -> None:
        """Replace the run in DIR by the finished one in DIR/.overwrite: the old run's outputs go,
        the new ones move in (summary.json last), signals held off meanwhile."""
        stage, d = self.rd.path, self.out
        self.rd.close()
        new = sorted(p.name for p in stage.iterdir())
        with _signals_held():
            for old in self._outputs(d):
                if old.name not in new:
                    shutil.rmtree(old) if old.is_dir() else old.unlink()
            for name in (*(n for n in new if n != SUMMARY), SUMMARY):
                target = d / name
                if target.is_dir():
                    shutil.rmtree(target)
                os.replace(stage / name, target)
            stage.rmdir()
        self.rd = RunDir(d, quiet=self.quiet)     # run.log of the new run, for the last lines
        self.staged = False

    @staticmethod
    def _outputs(d: Path) -> list:
        """What a run leaves in its folder (its files, XDMF fields, published-layout folder), not
        the lock, the stage or a user's other files."""
        keep = {STAGE, ".alefsi.lock"}
        return [p for p in d.iterdir() if p.name not in keep and (
            p.name in (RUN_INPUT, LOG, *OUTPUTS)
            or p.name.startswith("fields") and p.suffix in (".xdmf", ".h5")
            or p.is_dir() and (p / "alefsi_layout.json").exists())]

    def fail(self, exc: BaseException) -> None:
        if self.rd is not None:
            self.rd.log_failure(exc)

    def close(self) -> None:
        """Close the folder and release the lock; an --overwrite run that did not finish leaves the
        old run as it was and its own log as DIR/run.log.unfinished (its other files go)."""
        if self.rd is not None:
            self.rd.close()
            if self.staged:
                stage = self.rd.path
                if (stage / LOG).exists():
                    os.replace(stage / LOG, self.out / f"{LOG}.unfinished")
                if (stage / PERIODIC_STATE).exists():     # what a failed solve reached: kept too
                    os.replace(stage / PERIODIC_STATE, self.out / UNFINISHED_STATE)
                shutil.rmtree(stage, ignore_errors=True)
                self.staged = False
        if self.lock is not None:
            self.lock.release()

    def __enter__(self) -> "RunWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        """`with RunWriter(...) as writer:` a failure (any exception, Ctrl-C too) is logged to
        run.log, then the folder is closed and unlocked (close); the exception goes on."""
        try:
            if exc is not None:
                self.fail(exc)
        finally:
            self.close()
        return False
