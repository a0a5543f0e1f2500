"""The run of one case: steps, step recovery, checkpoints, cycle stop, reductions, outputs.

Public API: `simulate(case, numerics=None, out=None, quiet=False, compare=True, resume=False)
-> RunResult` and `resume(run_dir)`.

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
"""
from __future__ import annotations

import time

import numpy as np

from alefsi.config.case import Case, Numerics, preset
from alefsi.errors import CheckpointError, SolverError
from alefsi.output.results import RunResult, build_summary, reduce_series

__all__ = ["simulate", "resume"]


def simulate(case: Case, numerics: Numerics = None, out=None, quiet: bool = False,
             compare: bool = True, resume: bool = False, overwrite: bool = False,
             theory: str = "paper") -> RunResult:
    """Run the ALE-FSI model for `case` with `numerics` (default: preset 'fast', as the CLI).

    out: run directory (run.json, summary.json, series.npz, snapshot_T0.npz, run.log, checkpoint.npz
         while running, fields*.xdmf if asked); None writes nothing.
    compare: add theory-vs-simulation RMSEs (alefsi.data.compare) to the summary; theory: against the
         paper's equations ("paper") or the published script's ("published-script").
    resume: continue the killed run in `out` from its checkpoint (case and numerics must be those of
         its run.json; `alefsi.resume(out)` reads them for you).
    overwrite: a new run into a folder holding a finished run or a resumable checkpoint raises
         RunExistsError unless overwrite=True (then their files are removed first).
    Any failure of the run is also written to out/run.log (with the traceback of an unexpected one)."""
    import dolfin
    from alefsi.output.rundir import RunDir
    from alefsi.fem.parallel import check_mpi
    if not isinstance(case, Case):
        raise TypeError(f"case must be an alefsi.config.case.Case (got {type(case).__name__})")
    num = preset("fast") if numerics is None else numerics
    if not isinstance(num, Numerics):
        raise TypeError(f"numerics must be an alefsi.config.case.Numerics (got {type(num).__name__})")
    if resume and out is None:
        raise ValueError("resume=True needs the run directory (out)")
    if case.control != "pressure":
        raise ValueError("flow-rate control is solved by the perturbation method only "
                         "(--method perturbation); the time-domain model imposes the inlet pressure")
    dolfin.set_log_level(dolfin.LogLevel.WARNING)
    check_mpi(num, dolfin.MPI.size(dolfin.MPI.comm_world), resume)
    root = dolfin.MPI.rank(dolfin.MPI.comm_world) == 0
    # under MPI only rank 0 writes and prints; all ranks compute the same reduced outputs
    if out is not None and root and not resume:
        from .checkpoint import refuse_to_overwrite
        refuse_to_overwrite(out, overwrite)
    rd = RunDir(out, quiet=quiet) if out is not None and root else None
    quiet = quiet or not root
    try:
        run = _Run(case, num, rd, quiet, compare, out)
        run.theory_variant = theory
        return run.execute(resume)
    except BaseException as exc:
        if rd is not None:
            rd.log_failure(exc)
        raise
    finally:
        if rd is not None:
            rd.close()


def resume(run_dir, quiet: bool = False, compare: bool = True) -> RunResult:
    """Continue a killed run from run_dir/checkpoint.npz with the inputs of run_dir/run.json."""
    from .checkpoint import read_run_input
    case, num = read_run_input(run_dir)
    return simulate(case, num, out=run_dir, quiet=quiet, compare=compare, resume=True)


class _Series:
    """Reduced outputs per step, preallocated for the whole run."""
    names = ("P", "UY", "UZ", "Q_in", "Q_out", "coupling_its", "newton_fs", "newton_mesh", "substeps")

    def __init__(self, N: int, nst: int):
        self.P, self.UY, self.UZ = (np.zeros((N, nst)) for _ in range(3))
        self.Q_in, self.Q_out = np.zeros(N), np.zeros(N)
        self.coupling_its, self.newton_fs, self.newton_mesh, self.substeps = (
            np.zeros(N, dtype=int) for _ in range(4))

    def upto(self, n: int) -> dict:
        return {k: getattr(self, k)[:n] for k in self.names}

    def load(self, arrays: dict, n: int) -> None:
        for k in self.names:
            if k not in arrays or len(arrays[k]) != n:
                raise CheckpointError(f"checkpoint series {k!r} missing or of the wrong length")
            getattr(self, k)[:n] = arrays[k]


class _Run:
    def __init__(self, case, num, rd, quiet, compare, out=None):
        from pathlib import Path
        from .checkpoint import run_key
        self.case, self.num, self.rd, self.quiet, self.compare = case, num, rd, quiet, compare
        self.out = Path(out) if out is not None else None     # every rank (rd: rank 0 only)
        self.key = run_key(case, num)
        self.recoveries = []
        self.cycle_change = []
        self.checkpoints = 0
        self.resumed_from = None
        self.min_det_F = float("inf")
        self.loop_time_before = 0.0       # loop time of the run(s) before a resume
        self.bar = None                   # the terminal progress bar of the loop (alefsi.output.progress)

    def log(self, msg):
        if self.bar is not None:
            self.bar.clear()                 # the terminal bar (alefsi.output.progress) gives way
        if self.rd is not None:
            self.rd.log(msg)
        elif not self.quiet:
            print(msg, flush=True)

    # ------------------------------------------------------------------ set-up
    def execute(self, resume: bool) -> RunResult:
        from .checkpoint import write_run_input
        from alefsi.fem.sampling import Sampler
        from .solver import FSISolver
        from alefsi.config.validate import resolution_warnings
        case, num, rd = self.case, self.num, self.rd
        self.t_start = time.time()
        self.resolution = resolution_warnings(case, num)      # before any mesh is built
        for msg in self.resolution:
            self.log(f"[alefsi] warning: {msg}")
        if rd is not None and not resume:
            self._clear_earlier_outputs()
            write_run_input(rd.path, case, num)
        self.solver = solver = FSISolver(case, num)
        self.sampler = Sampler(solver.cm, solver.W, solver.Vm, num.n_stations)
        self.layout = None
        if num.write_published_layout:
            from .published import PublishedLayout
            self.layout = PublishedLayout(solver, rd.path if rd is not None else None,
                                          root=solver.par.root)
            if self.layout.dir is not None:
                self.log(f"[alefsi] published layout: the last cycle's files go to {self.layout.dir}")
        self.series = _Series(num.n_steps, num.n_stations)
        n_start = 0
        if resume:
            n_start = self._load_checkpoint()
        elif num.init == "theory":
            from .initial import set_theory_state
            set_theory_state(solver)
        else:
            solver.apply_initial_conditions()
        self.t_setup = time.time() - self.t_start
        self.log(f"[alefsi] {case.label or 'case'}: Wo={case.groups.Wo:.4g} gamma={case.groups.gamma:.4g} "
                 f"beta={case.beta:.4g}; mesh {num.mesh} {solver.sizes['cells']} cells, "
                 f"{solver.sizes['dofs_fs']} fs dofs; dt=2pi/{num.steps_per_cycle}, {num.cycles} cycles; "
                 f"setup {self.t_setup:.1f} s" + (f"; RESUMED from step {n_start}" if resume else ""))
        return self._loop(n_start)

    def _clear_earlier_outputs(self) -> None:
        """Outputs of an earlier run in the folder must not look like this run's."""
        from .checkpoint import CHECKPOINT
        for name in ("summary.json", CHECKPOINT, "series.npz", "snapshot_T0.npz"):
            if (self.rd.path / name).exists():
                (self.rd.path / name).unlink()
                self.log(f"[alefsi] removed {name} of an earlier run in {self.rd.path}")

    def _load_checkpoint(self) -> int:
        from .checkpoint import load_checkpoint
        rd, solver = self.rd, self.solver
        n_start, state, arrays, info = load_checkpoint(self.out, self.key, solver.state_sizes())
        ranks = int(info.get("mpi_ranks", 1))
        if info.get("dof_order") == "vertex":       # any number of ranks (FSISolver.state_order)
            solver.set_state(solver.local_state(state))
        elif ranks == 1 == solver.par.size:         # written before the vertex order: dolfin's
            solver.set_state(state)
        else:
            raise CheckpointError(f"{self.out}: the checkpoint holds dolfin's dof order of {ranks} "
                                  f"rank(s) (an earlier alefsi version); resume it serially, as it "
                                  f"was written" if ranks == 1 else
                                  f"{self.out}: the checkpoint was written by {ranks} MPI ranks in "
                                  f"dolfin's dof order (an earlier alefsi version), which depends on "
                                  f"the partition; it cannot be resumed reliably: start the run again")
        solver.invalidate()                # as the uninterrupted run did after writing it
        solver.set_counters(info.get("factorizations", {}))
        self.series.load(arrays, n_start)
        self.cycle_change = list(info.get("cycle_change", []))
        self.recoveries = list(info.get("recoveries", []))
        self.checkpoints = int(info.get("checkpoints", 0))
        self.min_det_F = float(info.get("min_det_F", float("inf")))
        self.loop_time_before = float(info.get("loop_time_s", 0.0))
        self.resumed_from = n_start
        if rd is not None:
            rd.fields_name = f"fields_resumed_step{n_start}.xdmf"
            for tmp in rd.path.glob(".*.tmp"):            # half-written files of the killed run
                tmp.unlink()
        return n_start

    # ------------------------------------------------------------------ loop
    def _loop(self, n_start: int) -> RunResult:
        num, solver, rd = self.num, self.solver, self.rd
        spc, N = num.steps_per_cycle, num.n_steps
        ck = num.checkpoint_interval
        xdmf_steps = {int(round(ph / num.dt)) % spc for ph in num.xdmf_phases}
        from alefsi.output.progress import Bar
        self.stopped_early = False
        self.t_loop = t_loop = time.time()
        self.n_start = n_done = n_start
        self.bar = Bar(N - n_start, self.case.label or "simulate", enabled=not self.quiet,
                       at_most=num.stop_tol is not None)
        for n in range(n_start + 1, N + 1):
            t = n * num.dt
            info = self._advance(n, t)
            self._record(n, info)
            self._write_layout(n)
            n_done = n
            self.bar.update(n - n_start)
            if rd is not None and xdmf_steps and (n % spc) in xdmf_steps:
                v_f, p_f = solver.vp.split(deepcopy=True)
                v_f.rename("v", "velocity"); p_f.rename("p", "pressure")
                rd.write_fields(t, [v_f, p_f, solver.uhat])
            if num.progress_every and n % num.progress_every == 0 and n % spc:
                self.log(f"  step {n}/{N} t={t:.4f} coupling {info['coupling']} newton "
                         f"{info['newton_fs']}+{info['newton_mesh']}; {self._eta(n, t_loop)}")
            if n % spc == 0 and self._end_of_cycle(n, time.time() - t_loop):
                self.stopped_early = True
                break
            if ck and n % ck == 0 and n < N:
                self._checkpoint(n, time.time() - t_loop)
        self.bar.close()
        self.wall_loop = self.loop_time_before + time.time() - t_loop
        return self._finish(n_done)

    def _write_layout(self, n: int) -> None:
        """The published files: steps n >= N - spc (one cycle, both ends, as the published scripts),
        or a rolling window of spc + 1 files when the run may stop early."""
        num = self.num
        if self.layout is None:
            return
        if num.stop_tol is None:
            if n >= num.n_steps - num.steps_per_cycle:
                self.layout.write(n)
        else:
            self.layout.write(n, keep=num.steps_per_cycle + 1)

    def _eta(self, n: int, t_loop: float) -> str:
        from alefsi.output.progress import eta_text
        N = self.num.n_steps
        return eta_text(n - self.n_start, N - self.n_start, time.time() - t_loop,
                        at_most=self.num.stop_tol is not None)

    def _advance(self, n: int, t: float) -> dict:
        """One step with recovery by time-step halving."""
        solver, num = self.solver, self.num
        before = solver.get_state()
        try:
            return solver.step(n, t)
        except SolverError as exc:
            first = exc
            if not num.max_retries:
                solver.set_state(before)
                self._fail(n, None, exc, before)
            self.log(f"  step {n} t={t:.4f} failed: {exc}; retrying with smaller steps")
        last = first
        for k in range(1, num.max_retries + 1):
            solver.set_state(before)
            m = 2 ** k
            try:
                info = solver.substeps(n, t, m)
            except SolverError as exc:
                last = exc
                self.log(f"  step {n}: {m} sub-steps of dt/{m} failed too: {exc}")
                continue
            self.recoveries.append({"step": n, "t": t, "substeps": m, "halvings": k,
                                    "reason": str(first)})
            self.log(f"  step {n} recovered with {m} backward-Euler sub-steps of dt/{m}; "
                     f"step size restored")
            return info
        solver.set_state(before)
        self._fail(n, last if last is not first else None, first, before)

    def _fail(self, n, last, first, before=None):
        """Save the last good state and the partial series, then raise with the whole story.

        first: the failure of the full step (its time and residual history are reported); last: the
        failure of the last retry with 2^max_retries sub-steps (None when no retry was made)."""
        num, rd = self.num, self.rd
        where = ""
        if rd is not None:
            z = self.series.upto(n - 1)
            rd.write_series(Z=self.sampler.Z, times=num.dt * np.arange(1, n), failed_step=n,
                            residual_history=np.array(first.history), **z)
            if before is not None:
                path = self._save(n - 1, before, z, failed_step=n)
                where = (f"; last good state (step {n - 1}) saved in {path}: `alefsi simulate --resume "
                         f"{rd.path} --max-retries K` tries more halvings, other numerics start anew")
        elif before is not None and not self.solver.par.serial:
            self._save(n - 1, before, self.series.upto(n - 1), failed_step=n)   # collective
        msg = first.reason
        if last is not None:
            msg += (f"; {num.max_retries} time-step halvings failed too (last, {2 ** num.max_retries} "
                    f"sub-steps: {last.reason} at t = {last.time:.6g})")
        err = SolverError(msg + where, n, n * num.dt, first.history)
        self.log(f"[alefsi] FAILED: {err}")
        raise err from None

    def _record(self, n: int, info: dict) -> None:
        s, smp, case = self.series, self.sampler, self.case
        i = n - 1
        s.coupling_its[i], s.newton_fs[i], s.newton_mesh[i] = (info["coupling"], info["newton_fs"],
                                                                info["newton_mesh"])
        s.substeps[i] = info.get("substeps", 1)
        self.min_det_F = min(self.min_det_F, info["min_det_F"])
        x = smp.values(self.solver.vp)
        m = smp.values(self.solver.uhat)
        u_scale = case.beta * case.h0
        q_scale = case.p0 * case.h0 ** 3 / (case.length * case.mu_f)
        s.P[i] = smp.pressure(x) / case.p0
        uy, uz = smp.interface(m)
        s.UY[i], s.UZ[i] = uy / u_scale, uz / u_scale
        s.Q_in[i], s.Q_out[i] = smp.flow_rates(x) / q_scale

    def _end_of_cycle(self, n: int, elapsed: float) -> bool:
        """Log the cycle; True when the cycle-stop criterion is met."""
        num, s = self.num, self.series
        spc = num.steps_per_cycle
        c = n // spc
        change = float("nan")
        if c >= 2:
            change = float(np.max(np.abs(s.P[n - spc:n].mean(0) - s.P[n - 2 * spc:n - spc].mean(0))))
            self.cycle_change.append(change)
        sl = slice(n - spc, n)
        self.log(f"  cycle {c}/{num.cycles} step {n} t={n * num.dt:.4f}: coupling its mean "
                 f"{s.coupling_its[sl].mean():.2f} max {s.coupling_its[sl].max()}, newton fs "
                 f"{s.newton_fs[sl].sum()} mesh {s.newton_mesh[sl].sum()}; max|d<P>/p0| {change:.3e}; "
                 f"{self._eta(n, time.time() - elapsed)}")
        if num.stop_tol is not None and c >= 2 and change < num.stop_tol:
            self.log(f"  stop: cycle-averaged pressure changed by {change:.3e} < stop_tol "
                     f"{num.stop_tol:g}")
            return True
        return False

    def _ck_info(self, elapsed: float, **extra) -> dict:
        return {"cycle_change": self.cycle_change, "recoveries": self.recoveries,
                "checkpoints": self.checkpoints, "min_det_F": self.min_det_F,
                "factorizations": self.solver.factorizations, "mpi_ranks": self.solver.par.size,
                "dof_order": "vertex", "loop_time_s": self.loop_time_before + elapsed, **extra}

    def _save(self, n: int, state: dict, series: dict, **extra):
        """checkpoint.npz of step n (global vectors, written by rank 0; collective under MPI)."""
        from .checkpoint import save_checkpoint
        full = self.solver.global_state(state)
        if self.rd is None:
            return None
        return save_checkpoint(self.rd.path, self.key, n, full, series,
                               self._ck_info(time.time() - self.t_loop, **extra))

    def _checkpoint(self, n: int, elapsed: float) -> None:
        # renewed kept factors at every checkpoint, written or not: the arithmetic of a run does not
        # depend on whether it had a run directory, and a resumed run (fresh factors) repeats it
        self.solver.invalidate()
        if self.out is None:
            return
        self.checkpoints += 1
        self._save(n, self.solver.get_state(), self.series.upto(n))
        self.log(f"  checkpoint step {n}")

    # ------------------------------------------------------------------ reductions and outputs
    def _not_periodic_warning(self, N: int) -> list:
        num = self.num
        if num.stop_tol is None or self.stopped_early:
            return []
        last = self.cycle_change[-1] if self.cycle_change else float("nan")
        msg = (f"not periodic yet: the cycle-averaged pressure still changed by {last:.3e} p0 in "
               f"the last cycle (stop_tol {num.stop_tol:g}) after {N // num.steps_per_cycle} cycles; "
               f"the streaming results carry that transient (raise cycles)")
        self.log(f"[alefsi] warning: {msg}")
        return [msg]

    def _finish(self, N: int) -> RunResult:
        case, num, rd, solver = self.case, self.num, self.rd, self.solver
        spc = num.steps_per_cycle
        z = self.series.upto(N)
        times = num.dt * np.arange(1, N + 1)
        if N < spc:
            raise SolverError("fewer steps than one cycle: no reductions possible", N,
                              times[-1] if N else 0.0)
        warnings = list(self.resolution) + self._not_periodic_warning(N)
        result = reduce_series(z, times, self.sampler.Z, spc, case.beta, rd.path if rd else None)
        wall = time.time() - self.t_start
        run = {"steps": N, "warnings": warnings, "cycles_completed": N // spc,
               "stopped_early": self.stopped_early, "cycle_change_P": self.cycle_change,
               "wall_time_s": wall, "setup_time_s": self.t_setup, "loop_time_s": self.wall_loop,
               "resumed_from_step": self.resumed_from, "checkpoints_written": self.checkpoints,
               "recoveries": self.recoveries, "min_det_F": self.min_det_F}
        summary = build_summary(result, case=case, numerics=num, key=self.key, mesh=solver.sizes,
                                run=run, series=z,
                                solver={"factorizations": solver.factorizations,
                                        "residual_scale": solver.r_scale,
                                        "residual_roundoff_floor": solver.r_floor})
        if self.compare:
            summary["rmse"] = self._rmse(result)
        result.summary = summary
        self._write_outputs(result, z, times, wall)
        return result

    def _rmse(self, result) -> dict:
        from alefsi.data.compare import compare_with_theory
        try:
            return compare_with_theory(self.case, result, self.theory_variant)
        except ImportError as exc:        # theory not available: say so in the summary
            self.log(f"  warning: no theory comparison ({exc})")
            return {"error": f"theory unavailable: {exc}"}

    def _write_outputs(self, result, z, times, wall) -> None:
        from .checkpoint import CHECKPOINT
        from alefsi.fem.snapshot import snapshot
        rd, N = self.rd, result.times.size
        snap = snapshot(self.solver)                 # collective under MPI
        if rd is None:
            return
        rd.write_series(Z=self.sampler.Z, times=times, **z)
        snap["t"] = np.array(times[-1])
        rd.write_snapshot(**snap)
        rd.write_summary(result.summary)             # last: its presence marks a complete run
        ckp = rd.path / CHECKPOINT
        if ckp.exists():
            ckp.unlink()
        rm = {k: round(v, 5) for k, v in result.summary.get("rmse", {}).items()
              if k.startswith("rmse") and isinstance(v, float)}
        self.log(f"[alefsi] done: {N} steps in {wall:.1f} s ({self.wall_loop / N:.3f} s/step); "
                 f"rmse {rm}")
