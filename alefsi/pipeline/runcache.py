"""The run cache of `figure` and `reproduce`: simulations of the paper's cases keyed by a hash of
(case metadata, numerics), computed on demand (in this process or `jobs` spawned processes) and
reused; and cached grids of frequency-domain cases (`grid`: the perturbation FEM or harmonic
balance).  A figure asks this object for data (`get`, `grid`); it never runs a solver itself.  Nothing here imports dolfin until
a run is missing.
"""
from __future__ import annotations

import hashlib
import json
import multiprocessing as mp
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from alefsi.config.case import Case
from alefsi.config.presets import preset as _preset
from alefsi.errors import CheckpointError, InputError
from alefsi.output.progress import eta_text
from alefsi.output.rundir import CHECKPOINT, SUMMARY, checkpoint_step, load_run, run_key

from . import methods
from . import sweep as sweeps

__all__ = ["RunCache", "SimulationFailed"]


class SimulationFailed(RuntimeError):
    """A simulation the figures need failed (the message says which and where its run.log is)."""


def _compute(case, num, run_dir, quiet: bool, comm=None, method: str = "time") -> None:
    """Run into run_dir (alefsi.pipeline.methods.run); a run killed earlier (checkpoint.npz of the
    same inputs) is resumed."""
    if (Path(run_dir) / CHECKPOINT).exists():
        try:
            methods.run(method, case, num, out=run_dir, quiet=quiet, resume=True, comm=comm)
            return
        except CheckpointError as exc:
            print(f"[reproduce] cannot resume {run_dir} ({exc}); starting again", file=sys.stderr,
                  flush=True)
            # the cache's own folder: its unusable checkpoint is replaced (said above)
            methods.run(method, case, num, out=run_dir, quiet=quiet, overwrite=True, comm=comm)
            return
    methods.run(method, case, num, out=run_dir, quiet=quiet, comm=comm)


def _grid_one(cache: dict, grid: dict) -> int:
    """One grid into the cache on an MPI worker (every dolfin object on its MPI.comm_self): the
    number of rows."""
    runs = RunCache(cache["root"], preset=cache["preset"], progress=False, solid=cache["solid"],
                    method=cache["method"])
    return len(runs.grid(**grid, comm_self=True))


def _simulate_one(Wo: float, gamma: float, preset_name: str, solid: str, run_dir: str,
                  quiet: bool, comm_self: bool = False, method: str = "time") -> str:
    """One cached run (a top-level function so that a process pool or an MPI worker can call it;
    comm_self: every dolfin object on this rank's MPI.comm_self)."""
    comm = None
    if comm_self:
        import dolfin
        comm = dolfin.MPI.comm_self
    _compute(Case.paper(Wo, gamma), _preset(preset_name, solid=solid), run_dir, quiet, comm, method)
    return run_dir


class RunCache:
    """Simulation results keyed by a hash of (case metadata, numerics); computed on demand."""

    def __init__(self, root, preset: str = "fast", progress=True, label: str = "reproduce",
                 solid: str = None, jobs: int = 1, method: str = "time"):
        self.root = Path(root)
        self.method = method              # of the simulations (`get`; any method of the registry)
        self.jobs = jobs                  # processes for the simulations and the perturbation grids
        self.preset = preset
        self.solid = solid or _preset(preset).solid    # the solid law of the runs (default: the preset's)
        self.progress = progress
        self.label = label
        self._mem = {}
        self.computed, self.reused = [], []
        self.notes = []                   # what a figure drawn from this cache lacks (grid cases that failed)

    def numerics(self):
        num = _preset(self.preset)
        return num if num.solid == self.solid else num.with_(solid=self.solid)

    def key(self, Wo: float, gamma: float):
        """(case, numerics, the run key's first 16 characters: the one a run's run.json holds)."""
        case, num = Case.paper(Wo, gamma), self.numerics()
        return case, num, run_key(case, num, self.method)[:16]

    def run_dir(self, Wo: float, gamma: float) -> Path:
        h = self.key(Wo, gamma)[2]
        method = "" if self.method == "time" else f"_{self.method.replace('-', '_')}"
        return self.root / f"Wo{Wo:g}_gamma{gamma:g}_{self.preset}{method}_{h}"

    def _note(self, d: Path, computed: bool) -> None:
        lst = self.computed if computed else self.reused
        if d not in self.computed and d not in self.reused:
            lst.append(d)

    def plan(self, cases) -> tuple:
        """(to compute, cached): the distinct (Wo, gamma) of `cases` without / with a finished run."""
        todo, cached = [], []
        for c in dict.fromkeys(tuple(c) for c in cases):
            (cached if (self.run_dir(*c) / SUMMARY).exists() else todo).append(c)
        return todo, cached

    def say(self, msg: str) -> None:
        if self.progress:
            print(f"[{self.label}] {msg}", file=sys.stderr, flush=True)

    def prefetch(self, cases, jobs: int = 1) -> None:
        """Compute every missing run of `cases`, `jobs` at a time in separate processes, with a line
        per finished simulation (percentage, elapsed, ETA)."""
        todo, cached = self.plan(cases)
        for c in cached:
            self._note(self.run_dir(*c), False)
        if not todo:
            return
        t0, n = time.monotonic(), len(todo)
        done = lambda k: eta_text(k, n, time.monotonic() - t0, unit="simulations")  # noqa: E731
        if jobs <= 1:
            for k, (Wo, g) in enumerate(todo):
                self.say(f"simulation {k + 1}/{n}: Wo={Wo:g} gamma={g:g} (preset {self.preset})")
                try:
                    self.get(Wo, g, announce=False)
                except (RuntimeError, ValueError) as exc:
                    raise SimulationFailed(f"simulation Wo={Wo:g} gamma={g:g} failed: {exc} (see "
                                           f"{self.run_dir(Wo, g) / 'run.log'})") from exc
                self.say(f"done Wo={Wo:g} gamma={g:g}; {done(k + 1)}")
            return
        self.say(f"{n} simulations, {jobs} at a time (preset {self.preset})")
        with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn")) as pool:
            futs = {pool.submit(_simulate_one, Wo, g, self.preset, self.solid, str(self.run_dir(Wo, g)),
                                True, False, self.method):
                    (Wo, g) for Wo, g in todo}
            for k, f in enumerate(as_completed(futs)):
                Wo, g = futs[f]
                d = self.run_dir(Wo, g)
                try:
                    f.result()
                except Exception as exc:
                    raise SimulationFailed(f"simulation Wo={Wo:g} gamma={g:g} failed: {exc} "
                                           f"(see {d / 'run.log'})") from exc
                self._note(d, True)
                self.say(f"done Wo={Wo:g} gamma={g:g} -> {d}; {done(k + 1)}")

    def get(self, Wo: float, gamma: float, announce: bool = True) -> dict:
        """The reduced arrays of the run (summary.json arrays + series.npz), computing it if missing."""
        if (Wo, gamma) in self._mem:
            return self._mem[(Wo, gamma)]
        case, num, _ = self.key(Wo, gamma)
        d = self.run_dir(Wo, gamma)
        if (d / SUMMARY).exists():
            self._note(d, False)
        else:
            if announce:
                self.say(f"simulating Wo={Wo:g} gamma={gamma:g} (preset {self.preset}) -> {d}")
            _compute(case, num, d, quiet=not self.progress, method=self.method)
            self._note(d, True)
        data = load_run(d)
        self._mem[(Wo, gamma)] = data
        return data

    def grid(self, Wos, gammas, method: str = "perturbation", beta: float = 0.0034, eps=None,
             profiles: bool = False, comm_self: bool = False, engine: str = "local",
             **overrides) -> list:
        """Rows of alefsi.pipeline.sweep (a frequency-domain `method`: the perturbation FEM or
        harmonic balance; the cache's preset and solid law, Numerics fields replaced by
        `overrides`) for the grid, cached as a sweep folder in the run cache (keyed by the method,
        the grid and the numerics).  Complete only when every case of the grid has its row: a
        missing or interrupted grid is computed (resumed: only its missing cases; `jobs`
        processes).  Cases that failed are NaN rows (validity "failed"): said in `notes`, so
        that a figure drawn from them says so.  profiles=True: each row also carries its
        streaming pressure profile (Z_profile, P1_profile)."""
        num = self.numerics().with_(**overrides)
        folder = self.grid_folder(Wos, gammas, method, beta, eps, **overrides)
        done, total = sweeps.progress(folder)
        plan = sweeps._grid(Wos, gammas)
        if done < len(plan) or total != len(plan):
            self.say(f"{method} on {len(plan)} cases (beta {beta:g}; {done} cached) -> {folder}")
            sweeps.sweep(Wos, gammas, method=method, numerics=num, beta=beta, eps=eps,
                         log=self.say, jobs=self.jobs, out=folder, overwrite=True,
                         resume=total == len(plan), comm_self=comm_self, engine=engine)
        got = sweeps.read_rows(folder, plan)
        if len(got) != len(plan):
            raise InputError(f"{folder} holds {len(got)} of the {len(plan)} cases of its grid after "
                             f"computing it: remove {folder} to compute it again")
        rows = [got[i] for i in range(len(plan))]
        failed = [r for r in rows if r.get("validity") == "failed"]
        if failed:
            note = (f"{len(failed)} of the {len(rows)} {method} cases of {folder.name} failed (no "
                    f"value: blank in the figure), e.g. Wo={failed[0]['Wo']:g} "
                    f"gamma={failed[0]['gamma']:g}: {failed[0].get('validity_reasons', '')[:200]}")
            if note not in self.notes:
                self.notes.append(note)
        if not profiles:
            rows = [{k: v for k, v in r.items() if k not in ("Z_profile", "P1_profile")} for r in rows]
        return rows

    def grid_status(self, Wos, gammas, method: str = "perturbation", beta: float = 0.0034, eps=None,
                    profiles: bool = False, **overrides) -> tuple:
        """(cases cached, cases of the grid) of a grid (RunCache.grid's arguments): its rows
        counted against its plan."""
        folder = self.grid_folder(Wos, gammas, method, beta, eps, **overrides)
        done, total = sweeps.progress(folder)
        n = len(sweeps._grid(Wos, gammas))
        return (done if total == n else 0), n

    # ---------------------------------------------------------------- tasks (job arrays, MPI)
    def task_done(self, task) -> bool:
        """Whether a reproduce task (alefsi.pipeline.reproduce.Task) is complete in the cache: a
        finished run (its summary.json, written last), or every case of a grid."""
        if task.kind == "simulation":
            return (self.run_dir(*task.args) / SUMMARY).exists()
        done, n = self.grid_status(**task.grid)
        return done == n

    def task_state(self, task) -> str:
        """'' when complete, else what is missing ('not computed', '8 of 28 cases', 'a checkpoint
        at step 120': resumable)."""
        if self.task_done(task):
            return ""
        if task.kind == "simulation":
            d = self.run_dir(*task.args)
            step = checkpoint_step(d)
            return f"interrupted (checkpoint at step {step})" if step is not None else "not computed"
        done, n = self.grid_status(**task.grid)
        return f"{done} of {n} cases" if done else "not computed"

    def grid_folder(self, Wos, gammas, method: str = "perturbation", beta: float = 0.0034, eps=None,
                    profiles: bool = False, **overrides) -> Path:
        """The cache folder of a grid (keyed by the method, the grid and the numerics; the
        perturbation FEM's key has no method field, as before harmonic balance)."""
        num = self.numerics().with_(**overrides)
        what = {"Wo": list(map(float, Wos)), "gamma": list(map(float, gammas)), "beta": beta,
                "eps": eps, "numerics": num.as_dict()}
        if method != "perturbation":
            what["method"] = method
        key = hashlib.sha256(json.dumps(what, sort_keys=True, default=str).encode()).hexdigest()[:16]
        return self.root / f"{method.replace('-', '_')}_grid_{key}"

    def compute_task(self, task, mpi: bool = False) -> None:
        """Compute one task into the cache (nothing when it is there; its folder is locked while it
        is written).  mpi: every rank of the job takes part (a simulation on all of them, a grid
        scheduled by rank 0 on the others)."""
        if task.kind == "simulation":
            Wo, g = task.args
            case, num, _ = self.key(Wo, g)
            d = self.run_dir(Wo, g)
            if not (d / SUMMARY).exists():
                _compute(case, num, d, quiet=not self.progress, method=self.method)
            return
        self.grid(**task.grid, engine="mpi" if mpi else "local")

    def run_tasks_mpi(self, tasks, pool) -> list:
        """The tasks on an MPI pool (alefsi.pipeline.executors.mpi_root), each on one worker's
        MPI.comm_self; [(task, error or None)] in the order they finish, progress on rank 0."""
        futs, out, t0 = {}, [], time.monotonic()
        cache = {"root": str(self.root), "preset": self.preset, "solid": self.solid,
                 "method": self.method}
        for t in tasks:
            if self.task_done(t):
                if t.kind == "simulation":
                    self._note(self.run_dir(*t.args), False)
                continue
            if t.kind == "simulation":
                f = pool.submit(_simulate_one, *t.args, self.preset, self.solid,
                                str(self.run_dir(*t.args)), True, True, self.method)
            else:
                f = pool.submit(_grid_one, cache, t.grid)
            futs[f] = t
        for k, f in enumerate(as_completed(futs), 1):
            t, err = futs[f], f.exception()
            if t.kind == "simulation" and err is None:
                self._note(self.run_dir(*t.args), True)
            out.append((t, err))
            self.say(f"{'FAILED' if err else 'done'} {t.label}"
                     f"{': ' + str(err) if err else ''}; "
                     f"{eta_text(k, len(futs), time.monotonic() - t0, unit='tasks')}")
        return out
