"""The paper's figures, one module each, driven by the declarative specs in runs/figNN.toml.

A figure module exposes `render(spec, runs, out_dir) -> [files]`, `NEEDS_SIMULATION` and, when it needs
simulations, `simulation_cases(spec) -> [(Wo, gamma), ...]` (time-domain runs) and, optionally,
`perturbation_cases(spec) -> int` (perturbation-FEM cases it computes in render, cached as grids).  `runs` is a RunCache: simulations are
looked up by a hash of case + numerics and computed only when missing.  Theory-only figures never
import dolfin (the RunCache imports the solver lazily, on the first missing run).
"""
from __future__ import annotations

import importlib
import sys
import tomllib
from pathlib import Path

# 14 is not in the paper: the model-validity map of the perturbation FEM (issue 12)
FIGURES = {2: "fig02", 3: "fig03", 5: "fig05", 6: "fig06", 7: "fig07", 8: "fig08", 9: "fig09", 10: "fig10",
           11: "fig11", 12: "fig12", 13: "fig13", 14: "fig14"}
class SimulationFailed(RuntimeError):
    """A simulation the figures need failed (the message says which and where its run.log is)."""


def runs_dir() -> Path:
    """Folder of the figure specs: $ALEFSI_RUNS, else the checkout's runs/ (editable install)."""
    import os
    env = os.environ.get("ALEFSI_RUNS")
    d = Path(env) if env else Path(__file__).resolve().parents[2] / "runs"
    if not (d / "fig02.toml").exists():
        raise FileNotFoundError(f"figure specs not found in {d}: set ALEFSI_RUNS to the repository's runs/")
    return d


def spec_path(n: int) -> Path:
    return runs_dir() / f"fig{n:02d}.toml"


def load_spec(n: int) -> dict:
    if n not in FIGURES:
        raise ValueError(f"figure must be one of {sorted(FIGURES)} (got {n})")
    with open(spec_path(n), "rb") as fh:
        return tomllib.load(fh)


def perturbation_count(n: int) -> int:
    """How many perturbation-FEM cases figure n computes (0 for most figures)."""
    mod = module(n)
    count = getattr(mod, "perturbation_cases", None)
    return int(count(load_spec(n))) if count else 0


def module(n: int):
    return importlib.import_module(f".{FIGURES[n]}", __name__)


def _compute(case, num, run_dir, quiet: bool) -> None:
    """Run into run_dir; a run killed earlier (checkpoint.npz of the same inputs) is resumed."""
    from alefsi.timedomain.checkpoint import CHECKPOINT, CheckpointError
    from alefsi.timedomain.loop import simulate              # dolfin only now
    if (Path(run_dir) / CHECKPOINT).exists():
        try:
            simulate(case, num, out=run_dir, quiet=quiet, resume=True)
            return
        except CheckpointError as exc:
            print(f"[reproduce] cannot resume {run_dir} ({exc}); starting again", file=sys.stderr,
                  flush=True)
            # the cache's own folder: its unusable checkpoint is replaced (said above)
            simulate(case, num, out=run_dir, quiet=quiet, overwrite=True)
            return
    simulate(case, num, out=run_dir, quiet=quiet)


def _simulate_one(Wo: float, gamma: float, preset_name: str, solid: str, run_dir: str,
                  quiet: bool) -> str:
    """One cached run (a top-level function so that a process pool can call it)."""
    from alefsi.config.case import Case, preset
    _compute(Case.paper(Wo, gamma), preset(preset_name, solid=solid), run_dir, quiet)
    return run_dir


class RunCache:
    """Simulation results keyed by a hash of (case metadata, numerics); computed on demand."""

    def __init__(self, root, preset: str = "fast", progress=True, label: str = "reproduce",
                 solid: str = None, jobs: int = 1):
        from alefsi.config.case import preset as _preset
        self.root = Path(root)
        self.jobs = jobs                  # processes for the simulations and the perturbation grids
        self.preset = preset
        self.solid = solid or _preset(preset).solid    # the solid law of the runs (default: the preset's)
        self.progress = progress
        self.label = label
        self._mem = {}
        self.computed, self.reused = [], []

    def key(self, Wo: float, gamma: float):
        from alefsi.config.case import Case, preset
        case = Case.paper(Wo, gamma)
        num = self.numerics()
        from alefsi.timedomain.checkpoint import run_key          # the same key a run directory's run.json holds
        return case, num, run_key(case, num)[:16]

    def numerics(self):
        from alefsi.config.case import preset
        num = preset(self.preset)
        return num if num.solid == self.solid else num.with_(solid=self.solid)

    def run_dir(self, Wo: float, gamma: float) -> Path:
        h = self.key(Wo, gamma)[2]
        return self.root / f"Wo{Wo:g}_gamma{gamma:g}_{self.preset}_{h}"

    def _note(self, d: Path, computed: bool) -> None:
        lst = self.computed if computed else self.reused
        if d not in self.computed and d not in self.reused:
            lst.append(d)

    def plan(self, cases) -> tuple:
        """(to compute, cached): the distinct (Wo, gamma) of `cases` without / with a finished run."""
        todo, cached = [], []
        for c in dict.fromkeys(tuple(c) for c in cases):
            (cached if (self.run_dir(*c) / "summary.json").exists() else todo).append(c)
        return todo, cached

    def _say(self, msg: str) -> None:
        if self.progress:
            print(f"[{self.label}] {msg}", file=sys.stderr, flush=True)

    def prefetch(self, cases, jobs: int = 1) -> None:
        """Compute every missing run of `cases`, `jobs` at a time in separate processes, with a line
        per finished simulation (percentage, elapsed, ETA)."""
        import time
        from alefsi.output.progress import eta_text
        todo, cached = self.plan(cases)
        for c in cached:
            self._note(self.run_dir(*c), False)
        if not todo:
            return
        t0, n = time.monotonic(), len(todo)
        done = lambda k: eta_text(k, n, time.monotonic() - t0, unit="simulations")  # noqa: E731
        if jobs <= 1:
            for k, (Wo, g) in enumerate(todo):
                self._say(f"simulation {k + 1}/{n}: Wo={Wo:g} gamma={g:g} (preset {self.preset})")
                try:
                    self.get(Wo, g, announce=False)
                except (RuntimeError, ValueError) as exc:
                    raise SimulationFailed(f"simulation Wo={Wo:g} gamma={g:g} failed: {exc} (see "
                                           f"{self.run_dir(Wo, g) / 'run.log'})") from exc
                self._say(f"done Wo={Wo:g} gamma={g:g}; {done(k + 1)}")
            return
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor, as_completed
        self._say(f"{n} simulations, {jobs} at a time (preset {self.preset})")
        with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn")) as pool:
            futs = {pool.submit(_simulate_one, Wo, g, self.preset, self.solid, str(self.run_dir(Wo, g)),
                                True):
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
                self._say(f"done Wo={Wo:g} gamma={g:g} -> {d}; {done(k + 1)}")

    def get(self, Wo: float, gamma: float, announce: bool = True) -> dict:
        """The reduced arrays of the run (summary.json arrays + series.npz), computing it if missing."""
        if (Wo, gamma) in self._mem:
            return self._mem[(Wo, gamma)]
        case, num, _ = self.key(Wo, gamma)
        d = self.run_dir(Wo, gamma)
        if (d / "summary.json").exists():
            self._note(d, False)
        else:
            if announce:
                self._say(f"simulating Wo={Wo:g} gamma={gamma:g} (preset {self.preset}) -> {d}")
            _compute(case, num, d, quiet=not self.progress)
            self._note(d, True)
        data = load_run(d)
        self._mem[(Wo, gamma)] = data
        return data


def perturbation_grid(runs, Wos, gammas, beta: float = 0.0034, eps=None, profiles: bool = False,
                      **overrides) -> list:
    """Rows of alefsi.pipeline.sweep (perturbation FEM, the cache's preset and solid law, Numerics fields
    replaced by `overrides`) for the grid, cached as a CSV in the run cache (keyed by the grid and
    the numerics); computed when missing (runs.jobs processes).  profiles=True: each row also carries its streaming
    pressure profile (Z_profile, P1_profile) from the cached sweep_profiles.npz."""
    import csv
    import hashlib
    import json as _json
    import numpy as np
    from alefsi.pipeline.sweep import COLUMNS, sweep, write
    num = runs.numerics().with_(**overrides)
    key = hashlib.sha256(_json.dumps({"Wo": list(map(float, Wos)), "gamma": list(map(float, gammas)),
                                      "beta": beta, "eps": eps, "numerics": num.as_dict()},
                                     sort_keys=True, default=str).encode()).hexdigest()[:16]
    folder = runs.root / f"perturbation_grid_{key}"
    path, prof = folder / "sweep.csv", folder / "sweep_profiles.npz"
    if not path.exists() or (profiles and not prof.exists()):   # caches older than the profiles
        runs._say(f"perturbation FEM on {len(Wos) * len(gammas)} cases -> {folder}")
        write(sweep(Wos, gammas, method="perturbation", numerics=num, beta=beta, eps=eps,
                    log=runs._say, jobs=runs.jobs), folder)
    with open(path) as fh:
        rows = [{k: float(v) for k, v in r.items() if k in COLUMNS} for r in csv.DictReader(fh)]
    if profiles:
        try:
            with np.load(prof) as z:
                Z, P1 = z["Z"], z["P1"]
        except (OSError, ValueError, KeyError) as exc:
            raise ValueError(f"{prof} is damaged ({exc}): remove {folder} to compute it again") from None
        if P1.shape != (len(rows), Z.size):
            raise ValueError(f"{prof} does not match {path}: remove {folder} to compute it again")
        for r, p in zip(rows, P1):
            r["Z_profile"], r["P1_profile"] = Z, p
    return rows


def load_run(d) -> dict:
    """summary.json (with its arrays as numpy) merged with series.npz of one run directory."""
    import numpy as np
    from alefsi.output.rundir import read_json
    d = Path(d)
    try:
        s = read_json(d / "summary.json", "a finished run of the figure cache")
    except ValueError as exc:
        raise ValueError(f"{exc}; remove {d} to compute the run again") from None
    out = {k: (np.asarray(v) if isinstance(v, list) else v) for k, v in s.items()}
    try:
        with np.load(d / "series.npz") as z:
            out.update({f"series_{k}": z[k] for k in z.files})
    except (OSError, ValueError) as exc:
        raise ValueError(f"{d / 'series.npz'} is missing or damaged ({exc}): remove {d} to compute "
                         f"the run again") from None
    snap = d / "snapshot_T0.npz"
    if snap.exists():
        with np.load(snap) as z:
            out["snapshot"] = {k: z[k] for k in z.files}
    out["run_dir"] = str(d)
    return out


THEORY_VARIANTS = ("paper", "published-script")


def figure_variant(spec: dict, theory: str = None, solid: str = None) -> tuple:
    """(theory variant, solid law) a figure is drawn with: its spec's [variant] table (what matches
    what the paper reports; runs/figNN.toml says why), unless the command asks for another."""
    declared = spec.get("variant", {})
    v = theory or declared.get("theory", "paper")
    s = solid or declared.get("solid", "neohookean")
    if v not in THEORY_VARIANTS:
        raise ValueError(f"--theory must be one of {', '.join(THEORY_VARIANTS)} (got {v!r})")
    return v, s


def render(n: int, out_dir, runs: RunCache | None, theory: str = None, solid: str = None) -> list:
    """Figure n as PNG, PDF and CSV; the CSV's last two columns say which theory variant and solid
    law it was drawn with."""
    spec = load_spec(n)
    mod = module(n)
    spec["theory_variant"], spec["solid_law"] = figure_variant(spec, theory, solid)
    if mod.NEEDS_SIMULATION and runs is not None and runs.solid != spec["solid_law"]:
        raise ValueError(f"figure {n} is drawn with the {spec['solid_law']} solid but the run cache "
                         f"holds {runs.solid} runs (--solid)")
    files = mod.render(spec, runs if mod.NEEDS_SIMULATION else None, out_dir)
    for f in files:
        if f.suffix == ".csv":
            _tag_csv(f, spec["theory_variant"], spec["solid_law"] if mod.NEEDS_SIMULATION else "")
    return files


def _tag_csv(path: Path, variant: str, solid: str) -> None:
    """Append the columns theory_variant, solid_law to a figure's CSV (atomic rewrite)."""
    import os
    lines = path.read_text().splitlines()
    out = [lines[0] + ",theory_variant,solid_law"] + [ln + f",{variant},{solid}" for ln in lines[1:]]
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text("\n".join(out) + "\n")
    os.replace(tmp, path)
