"""The time-domain run of one case: steps, step recovery, checkpoints, cycle stop, reductions, outputs.

Entry point (the method registry's, alefsi.config.methods): `simulate(case, numerics=None, out=None,
quiet=False, compare=True, resume=False, overwrite=False, theory="paper") -> RunResult`.

Per step n (t_n = n dt):
  1. the state before the step is kept in memory;
  2. FSISolver.step: coupling iterations, then NaN/Inf and inverted-element (det F <= 0) checks;
  3. on SolverError: restore the state and redo the step as 2^k backward-Euler sub-steps,
     k = 1 .. max_retries (the outputs stay on the uniform grid t_n; the next regular step sees
     uniformly spaced history levels), logged and listed in summary["recoveries"]; when every retry
     fails: the state before the step is saved as checkpoint.npz, the partial series is written and
     SolverError says step, time, residual history and where the last good state is;
  4. reduced outputs sampled (pressure, interface displacement, flow rates);
  5. every checkpoint_interval steps: checkpoint.npz (temp file + rename) and the kept LU factors
     are renewed, so a resumed run repeats the uninterrupted arithmetic exactly;
  6. at the end of each cycle: cycle change of <P>, optional early stop.
The run folder (run.json, run.log, series, snapshot, summary) is the run writer's
(alefsi.output.writer), the same for every method.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from alefsi.config.case import Case
from alefsi.config.numerics import Numerics
from alefsi.config.presets import preset
from alefsi.config.validate import Check
from alefsi.errors import CheckpointError, SolverError
from alefsi.fem.health import corner_note
from alefsi.fem.snapshot import vertex_fields
from alefsi.output.progress import Bar, eta_text
from alefsi.output.results import RunResult, reduce_series
from alefsi.output.summary import time_extras
from alefsi.output.writer import RunWriter

from .checkpoint import load_checkpoint, save_checkpoint
from .initial import set_monolithic_state, set_theory_state
from .published import PublishedFiles
from .solver import FSISolver

__all__ = ["simulate"]

MESH_NEAR_FOLD = 0.1     # a failed run names the last good state's smallest det F below this


def simulate(case: Case, numerics: Numerics = None, out=None, quiet: bool = False,
             compare: bool = True, resume: bool = False, overwrite: bool = False,
             theory: str = "paper", comm=None, initial=None) -> RunResult:
    """Run the ALE-FSI model for `case` with `numerics` (default: preset 'fast', as the CLI).

    out: run directory (run.json, summary.json, series.npz, snapshot_T0.npz, run.log, checkpoint.npz
         while running, fields*.xdmf if asked); None writes nothing.
    compare: add theory-vs-simulation RMSEs (alefsi.output.rmse) to the summary; theory: against the
         paper's equations ("paper") or the published script's ("published-script").
    resume: continue the killed run in `out` from its checkpoint (case and numerics must be those of
         its run.json; `alefsi.resume(out)` reads them for you).
    overwrite: a new run into a folder holding a finished run or a resumable checkpoint raises
         RunExistsError unless overwrite=True (then the new run replaces them when it has finished:
         alefsi.output.writer).
    comm: the MPI communicator of the run (default every rank of the job; MPI.comm_self: a case of
         its own among independent ones, alefsi.pipeline.executors).
    initial: for init = another method's name ("perturbation", "harmonic-balance"): that method's
         periodic state, a function (case, numerics, channel) -> (x, info) with x a dof vector of the
         monolithic layout at T = 0 (the registry's `state`; alefsi.pipeline.methods.run supplies it).
    The rules of which inputs go together are checked by alefsi.pipeline.methods.run
    (alefsi.config.validate.check_run), the one entry of every method.
    Any failure of the run is also written to out/run.log (with the traceback of an unexpected one)."""
    import dolfin
    if not isinstance(case, Case):
        raise TypeError(f"case must be an alefsi.case.Case (got {type(case).__name__})")
    num = preset("fast") if numerics is None else numerics
    if not isinstance(num, Numerics):
        raise TypeError(f"numerics must be an alefsi.case.Numerics (got {type(num).__name__})")
    if resume and out is None:
        raise ValueError("resume=True needs the run directory (out)")
    if num.init in ("perturbation", "harmonic-balance") and initial is None and not resume:
        raise ValueError(f"init={num.init!r} needs that method's periodic state (initial=...): run "
                         f"through alefsi.simulate or alefsi.pipeline.methods.run, which supply it")
    dolfin.set_log_level(dolfin.LogLevel.WARNING)
    comm = dolfin.MPI.comm_world if comm is None else comm
    root = dolfin.MPI.rank(comm) == 0
    # under MPI only rank 0 writes and prints; all ranks compute the same reduced outputs
    with RunWriter(out, case, num, "time", quiet=quiet, root=root, compare=compare,
                   theory=theory, overwrite=overwrite, resume=resume) as writer:
        return TimeDomainRun(case, num, writer, resume, comm, initial).run()


class Series:
    """Reduced outputs per step, preallocated for the whole run."""
    names = ("P", "UY", "UZ", "Q_in", "Q_out", "P_in", "coupling_its", "newton_fs", "newton_mesh",
             "substeps")

    def __init__(self, N: int, nst: int, dt: float):
        self.P, self.UY, self.UZ = (np.zeros((N, nst)) for _ in range(3))
        self.Q_in, self.Q_out = np.zeros(N), np.zeros(N)
        self.P_in = np.zeros(N)              # the inlet pressure / p_c (flow control: the unknown)
        self.dt = dt
        self.coupling_its, self.newton_fs, self.newton_mesh, self.substeps = (
            np.zeros(N, dtype=int) for _ in range(4))

    def upto(self, n: int) -> dict:
        return {k: getattr(self, k)[:n] for k in self.names}

    def load(self, arrays: dict, n: int) -> None:
        if "P_in" not in arrays:            # a checkpoint of an earlier version: pressure control
            arrays = {**arrays, "P_in": np.cos(self.dt * np.arange(1, n + 1))}
        for k in self.names:
            if k not in arrays or len(arrays[k]) != n:
                raise CheckpointError(f"checkpoint series {k!r} missing or of the wrong length")
            getattr(self, k)[:n] = arrays[k]


@dataclass
class Bookkeeping:
    """What a run carries from step to step besides the state and the series (and what a
    checkpoint stores of it)."""
    cycle_change: list = field(default_factory=list)
    recoveries: list = field(default_factory=list)
    checkpoints: int = 0
    min_det_F: float = float("inf")
    corner_opening: float = float("inf")   # min over the run (alefsi.fem.health.corner_opening)
    corner_end: str = ""
    loop_time_before: float = 0.0      # loop time of the run(s) before a resume
    resumed_from: int = None

    def info(self, elapsed: float, factorizations: dict, ranks: int, **extra) -> dict:
        return {"cycle_change": self.cycle_change, "recoveries": self.recoveries,
                "checkpoints": self.checkpoints, "min_det_F": self.min_det_F,
                "corner_opening": self.corner_opening, "corner_end": self.corner_end,
                "factorizations": factorizations, "mpi_ranks": ranks, "dof_order": "vertex",
                "loop_time_s": self.loop_time_before + elapsed, **extra}

    @classmethod
    def from_info(cls, info: dict, step: int) -> "Bookkeeping":
        return cls(cycle_change=list(info.get("cycle_change", [])),
                   recoveries=list(info.get("recoveries", [])),
                   checkpoints=int(info.get("checkpoints", 0)),
                   min_det_F=float(info.get("min_det_F", float("inf"))),
                   corner_opening=float(info.get("corner_opening", float("inf"))),
                   corner_end=str(info.get("corner_end", "")),
                   loop_time_before=float(info.get("loop_time_s", 0.0)), resumed_from=step)


class TimeDomainRun:
    """One time-domain run, set up completely by the constructor (solver, sampler, series, the
    initial or resumed state), then `run()`: the loop and the outputs."""

    def __init__(self, case: Case, num: Numerics, writer: RunWriter, resume: bool, comm=None,
                 initial=None):
        self.case, self.num, self.writer = case, num, writer
        self.t_start = time.time()
        writer.start()                 # checks, the lock, the folder's rule, run.log, warnings, run.json
        self.solver = solver = FSISolver(case, num, comm=comm)
        self.sampler = solver.channel.sampler(solver.layout, num.n_stations)
        self.published = None
        if num.write_published_layout:
            self.published = PublishedFiles(solver, writer.path, root=solver.par.root)
            if self.published.dir is not None:
                writer.log(f"[alefsi] published layout: the last cycle's files go to {self.published.dir}")
        self.series = Series(num.n_steps, num.n_stations, num.dt)
        self.book = Bookkeeping()
        if resume:
            self.n_start = self._load_checkpoint()
        else:
            self.n_start = 0
            if num.start_for(case.beta) != num.init:
                writer.warn(f"init {num.init!r} at beta = {case.beta:.3g} > 0.05: starting from rest "
                            f"with the inlet amplitude ramped over the first cycle instead (the "
                            f"theory's O(beta) state is far from the model's at the clamped ends; "
                            f"docs/simulation.md, 'Large beta')")
            if num.start_for(case.beta) == "theory":
                writer.log(f"[alefsi] initial state: {set_theory_state(solver)}")
            elif initial is not None:
                x, done = initial(case, num, solver.channel)
                set_monolithic_state(solver, x)
                writer.log(f"[alefsi] initial state: {done}")
            else:
                solver.apply_initial_conditions()
        self.t_setup = time.time() - self.t_start
        self.t_loop = None
        writer.log(f"[alefsi] {case.label or 'case'}: Wo={case.groups.Wo:.4g} gamma={case.groups.gamma:.4g} "
                   f"beta={case.beta:.4g}; mesh {num.mesh} {solver.sizes['cells']} cells, "
                   f"{solver.sizes['dofs_by_block']['fluid_structure']} fs dofs; dt=2pi/{num.steps_per_cycle}, {num.cycles} "
                   f"cycles; setup {self.t_setup:.1f} s"
                   + (f"; RESUMED from step {self.n_start}" if resume else ""))

    def _load_checkpoint(self) -> int:
        solver, levels, out = self.solver, self.solver.levels, self.writer.out
        n_start, state, arrays, info = load_checkpoint(out, self.writer.key, levels.sizes())
        ranks = int(info.get("mpi_ranks", 1))
        if info.get("dof_order") == "vertex":       # any number of ranks (TimeLevels.order)
            levels.set_state(levels.local_state(state))
        elif ranks == 1 == solver.par.size:         # written before the vertex order: dolfin's
            levels.set_state(state)
        else:
            raise CheckpointError(f"{out}: the checkpoint holds dolfin's dof order of {ranks} "
                                  f"rank(s) (an earlier alefsi version); resume it serially, as it "
                                  f"was written" if ranks == 1 else
                                  f"{out}: the checkpoint was written by {ranks} MPI ranks in "
                                  f"dolfin's dof order (an earlier alefsi version), which depends on "
                                  f"the partition; it cannot be resumed reliably: start the run again")
        solver.invalidate()                # as the uninterrupted run did after writing it
        solver.set_counters(info.get("factorizations", {}))
        self.series.load(arrays, n_start)
        self.book = Bookkeeping.from_info(info, n_start)
        self.writer.resumed_from(n_start)
        return n_start

    # ------------------------------------------------------------------ loop
    def run(self) -> RunResult:
        num, solver, writer = self.num, self.solver, self.writer
        spc, N, n_start = num.steps_per_cycle, num.n_steps, self.n_start
        ck = num.checkpoint_interval
        xdmf_steps = {int(round(ph / num.dt)) % spc for ph in num.xdmf_phases}
        stopped_early, n_done = False, n_start
        self.t_loop = time.time()
        bar = Bar(N - n_start, self.case.label or "simulate", enabled=not writer.quiet,
                  at_most=num.stop_tol is not None)
        writer.before_log = bar.clear                  # the terminal bar gives way to log lines
        for n in range(n_start + 1, N + 1):
            t = n * num.dt
            info = self._advance(n, t)
            self._record(n, info)
            self._write_layout(n)
            n_done = n
            bar.update(n - n_start)
            if writer.path is not None and xdmf_steps and (n % spc) in xdmf_steps:
                v_f, p_f = solver.vp.split(deepcopy=True)[:2]      # (p_s of the mixed solid last)
                v_f.rename("v", "velocity"); p_f.rename("p", "pressure")
                writer.write_fields(t, [v_f, p_f, solver.uhat])
            if num.progress_every and n % num.progress_every == 0 and n % spc:
                writer.log(f"  step {n}/{N} t={t:.4f} coupling {info['coupling']} newton "
                           f"{info['newton_fs']}+{info['newton_mesh']}; {self._eta(n)}")
            if n % spc == 0 and self._end_of_cycle(n):
                stopped_early = True
                break
            if ck and n % ck == 0 and n < N:
                self._checkpoint(n)
        bar.close()
        writer.before_log = None
        wall_loop = self.book.loop_time_before + time.time() - self.t_loop
        return self._finish(n_done, stopped_early, wall_loop)

    def _write_layout(self, n: int) -> None:
        """The published files: steps n >= N - spc (one cycle, both ends, as the published scripts),
        or a rolling window of spc + 1 files when the run may stop early."""
        num = self.num
        if self.published is None:
            return
        if num.stop_tol is None:
            if n >= num.n_steps - num.steps_per_cycle:
                self.published.write(n)
        else:
            self.published.write(n, keep=num.steps_per_cycle + 1)

    def _eta(self, n: int) -> str:
        N = self.num.n_steps
        return eta_text(n - self.n_start, N - self.n_start, time.time() - self.t_loop,
                        at_most=self.num.stop_tol is not None)

    def _advance(self, n: int, t: float) -> dict:
        """One step with recovery by time-step halving."""
        solver, num, levels = self.solver, self.num, self.solver.levels
        before = levels.get_state()
        try:
            return solver.step(n, t)
        except SolverError as exc:
            first = exc
            if not num.max_retries:
                levels.set_state(before)
                self._fail(n, None, exc, before)
            self.writer.log(f"  step {n} t={t:.4f} failed: {exc}; retrying with smaller steps")
        last = first
        for k in range(1, num.max_retries + 1):
            levels.set_state(before)
            m = 2 ** k
            try:
                info = solver.substeps(n, t, m)
            except SolverError as exc:
                last = exc
                self.writer.log(f"  step {n}: {m} sub-steps of dt/{m} failed too: {exc}")
                continue
            self.book.recoveries.append({"step": n, "t": t, "substeps": m, "halvings": k,
                                         "reason": str(first)})
            self.writer.log(f"  step {n} recovered with {m} backward-Euler sub-steps of dt/{m}; "
                            f"step size restored")
            return info
        levels.set_state(before)
        self._fail(n, last if last is not first else None, first, before)

    def _fail(self, n, last, first, before=None):
        """Save the last good state and the partial series, then raise with the whole story.

        first: the failure of the full step (its time and residual history are reported); last: the
        failure of the last retry with 2^max_retries sub-steps (None when no retry was made)."""
        num, writer = self.num, self.writer
        where = ""
        if writer.path is not None:
            z = self.series.upto(n - 1)
            writer.write_partial(Z=self.sampler.Z, times=num.dt * np.arange(1, n), failed_step=n,
                                 residual_history=np.array(first.history),
                                 min_det_F=np.array(self.book.min_det_F), **z)
            if before is not None and writer.resumable:
                path = self._save(n - 1, before, z, failed_step=n)
                where = (f"; last good state (step {n - 1}) saved in {path}: `alefsi simulate --resume "
                         f"{writer.out} --max-retries K` tries more halvings, other numerics start anew")
            elif writer.staged:
                where = f"; the finished run in {writer.out} is kept (this --overwrite run is discarded)"
        elif before is not None and not self.solver.par.serial:
            self._save(n - 1, before, self.series.upto(n - 1), failed_step=n)   # collective
        msg = first.reason
        if last is not None:
            msg += (f"; {num.max_retries} time-step halvings failed too (last, {2 ** num.max_retries} "
                    f"sub-steps: {last.reason} at t = {last.time:.6g})")
        msg += self._mesh_note()
        err = SolverError(msg + where, n, n * num.dt, first.history)
        self.writer.log(f"[alefsi] FAILED: {err}")
        raise err from None

    def _mesh_note(self) -> str:
        """A note on the last good state's mesh when a cell there is close to folding (min det F of
        the mesh map < MESH_NEAR_FOLD) and where, and the opening of the fluid's corner at a
        clamped end when it is nearly shut (alefsi.fem.health.corner_note; collective under MPI)."""
        J, _, mid = self.solver.min_det_F()
        note = corner_note(self.sampler.corner_opening(self.sampler.values(self.solver.uhat)))
        note = f"; in the last good state {note}" if note else ""
        if not J < MESH_NEAR_FOLD:
            return note
        return (f"; the last good state's mesh is close to folding: min det F = {J:.3g} at (z, y) = "
                f"({mid[0]:.3g}, {mid[1]:.3g}) h0" + note)

    def _record(self, n: int, info: dict) -> None:
        s, smp, solver = self.series, self.sampler, self.solver
        i = n - 1
        s.coupling_its[i], s.newton_fs[i], s.newton_mesh[i] = (info["coupling"], info["newton_fs"],
                                                                info["newton_mesh"])
        s.substeps[i] = info.get("substeps", 1)
        s.P_in[i] = float(solver.p_in) / self.case.p0
        self.book.min_det_F = min(self.book.min_det_F, info["min_det_F"])
        u = smp.values(solver.uhat)
        opening, end = smp.corner_opening(u)
        if opening < self.book.corner_opening:
            self.book.corner_opening, self.book.corner_end = opening, end
        red = smp.reduced(smp.values(solver.vp), u, self.case)
        for k, v in red.items():
            getattr(s, k)[i] = v

    def _end_of_cycle(self, n: int) -> bool:
        """Log the cycle; True when the cycle-stop criterion is met."""
        num, s = self.num, self.series
        spc = num.steps_per_cycle
        c = n // spc
        change, text = float("nan"), "n/a (first cycle)"
        if c >= 2:
            change = float(np.max(np.abs(s.P[n - spc:n].mean(0) - s.P[n - 2 * spc:n - spc].mean(0))))
            self.book.cycle_change.append(change)
            text = f"{change:.3e}"
        sl = slice(n - spc, n)
        self.writer.log(f"  cycle {c}/{num.cycles} step {n} t={n * num.dt:.4f}: coupling its mean "
                        f"{s.coupling_its[sl].mean():.2f} max {s.coupling_its[sl].max()}, newton fs "
                        f"{s.newton_fs[sl].sum()} mesh {s.newton_mesh[sl].sum()}; max|d<P>/p0| "
                        f"{text}; {self._eta(n)}")
        if num.stop_tol is not None and c >= 2 and change < num.stop_tol:
            self.writer.log(f"  stop: cycle-averaged pressure changed by {change:.3e} < stop_tol "
                            f"{num.stop_tol:g}")
            return True
        return False

    def _save(self, n: int, state: dict, series: dict, **extra):
        """checkpoint.npz of step n (global vectors, written by rank 0; collective under MPI)."""
        full = self.solver.levels.global_state(state)
        if self.writer.path is None:
            return None
        info = self.book.info(time.time() - self.t_loop, self.solver.factorizations,
                              self.solver.par.size, **extra)
        return self.writer.checkpoint(lambda folder: save_checkpoint(folder, self.writer.key, n, full,
                                                                     series, info))

    def _checkpoint(self, n: int) -> None:
        # renewed kept factors at every checkpoint, written or not: the arithmetic of a run does not
        # depend on whether it had a run directory, and a resumed run (fresh factors) repeats it
        self.solver.invalidate()
        if self.writer.out is None:
            return
        self.book.checkpoints += 1
        self._save(n, self.solver.levels.get_state(), self.series.upto(n))
        self.writer.log(f"  checkpoint step {n}")

    # ------------------------------------------------------------------ reductions and outputs
    def _check_periodic(self, N: int, stopped_early: bool) -> None:
        num = self.num
        if num.stop_tol is None or stopped_early:
            return
        last = self.book.cycle_change[-1] if self.book.cycle_change else float("nan")
        self.writer.add_check(Check("transient", "caution", (
            f"not periodic yet: the cycle-averaged pressure still changed by {last:.3e} p0 in the "
            f"last cycle (stop_tol {num.stop_tol:g}) after {N // num.steps_per_cycle} cycles; the "
            f"streaming results carry that transient (raise cycles)")))

    def _finish(self, N: int, stopped_early: bool, wall_loop: float) -> RunResult:
        case, num, solver, book = self.case, self.num, self.solver, self.book
        spc = num.steps_per_cycle
        z = self.series.upto(N)
        times = num.dt * np.arange(1, N + 1)
        if N < spc:
            raise SolverError("fewer steps than one cycle: no reductions possible", N,
                              times[-1] if N else 0.0)
        self._check_periodic(N, stopped_early)
        result = reduce_series(z, times, self.sampler.Z, spc, case.beta)
        wall = time.time() - self.t_start
        run = {"cycles_completed": N // spc, "stopped_early": stopped_early,
               "cycle_change_P": book.cycle_change, "loop_time_s": wall_loop,
               "resumed_from_step": book.resumed_from, "checkpoints_written": book.checkpoints,
               "recoveries": book.recoveries, "min_det_F": book.min_det_F,
               "corner_opening": book.corner_opening, "corner_end": book.corner_end}
        extras = time_extras(run, z, num, {"factorizations": solver.factorizations,
                                           "residual_scale": solver.r_scale,
                                           "residual_roundoff_floor": solver.r_floor}, case)
        self.writer.summary(result, mesh=solver.sizes, steps=N, wall_time_s=wall,
                            setup_time_s=self.t_setup, extras=extras)
        snap = vertex_fields(solver.cm, solver.vp, solver.uhat, solver.par)      # collective
        if snap is not None:
            snap["t"] = np.array(times[-1])
        self.writer.finish(result, series={"Z": self.sampler.Z, "times": times, **z}, snapshot=snap)
        rm = {k: round(v, 5) for k, v in result.summary.get("rmse", {}).items()
              if k.startswith("rmse") and isinstance(v, float)}
        self.writer.log(f"[alefsi] done: {N} steps in {wall:.1f} s ({wall_loop / N:.3f} s/step); "
                        f"rmse {rm}")
        return result
