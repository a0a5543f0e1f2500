"""`alefsi figure N` and `alefsi reproduce`: the plan, the cached simulations, the figures, the RMSE
table against the paper's claims (with `--check`), and report.html.

Before any simulation both commands print what they will compute (and what is cached) with a time
estimate (alefsi.pipeline.plan); `--dry-run` stops there.  The table names, per quantity, the
restriction we use, the paper's stated value and that the paper's restriction is unknown; `--check`
makes the exit status 1 when a quantity is outside the bound we can justify for the preset
(alefsi.data.compare.JUSTIFIED_BOUNDS).  No dolfin import until a simulation is computed.
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from alefsi import figures
from alefsi.config import launcher
from alefsi.config.presets import PRESETS, preset
from alefsi.data.compare import JUSTIFIED_BOUNDS
from alefsi.errors import CLIError
from alefsi.output.rundir import write_bytes_atomic
from alefsi.pipeline.executors import ENGINES, mpi_root
from alefsi.pipeline.plan import describe_plan
from alefsi.pipeline.report import write_report
from alefsi.pipeline.reproduce import (
    figure_cases,
    figures_to_draw,
    plan_tasks,
    render_all,
    rmse_table,
    runs_rows,
)
from alefsi.pipeline.runcache import RunCache, SimulationFailed

from . import inputs

__all__ = ["add_figure_parsers", "run_cache", "cmd_figure", "cmd_reproduce"]


def run_cache(args, label: str) -> RunCache:
    """The RunCache of --cache (default OUT/runs) for --preset, every flag checked first."""
    if args.preset not in PRESETS:
        raise CLIError(f"--preset must be one of {', '.join(sorted(PRESETS))} (got {args.preset!r})")
    inputs.jobs_count(args.jobs)
    dry = getattr(args, "dry_run", False)
    args.out = inputs.output_dir(args.out, "--out") if not dry else inputs.path_of(args.out, "--out")
    cache = inputs.path_of(args.cache, "--cache") if args.cache is not None else args.out / "runs"
    if args.cache is not None and not dry:
        inputs.output_dir(cache, "--cache")
    return RunCache(cache, preset=args.preset, label=label, solid=getattr(args, "solid", None) or
                    "neohookean", jobs=args.jobs)


def _print_plan(what, runs, cases, jobs: int = 1, grid_cases: dict = None) -> None:
    todo, cached = runs.plan(cases)
    for line in describe_plan(what, todo, cached, runs.preset, preset(runs.preset), jobs=jobs,
                              grid_cases=grid_cases):
        print(line, flush=True)


def _prefetch(runs, cases, jobs: int = 1) -> bool:
    """Compute the missing runs; False (after one line on stderr) when a simulation failed."""
    try:
        runs.prefetch(cases, jobs=jobs)
    except SimulationFailed as exc:
        print(f"alefsi: {exc}", file=sys.stderr)
        return False
    return True


def cmd_figure(args) -> int:
    if args.n not in figures.FIGURES:
        raise CLIError(f"figure must be one of {sorted(figures.FIGURES)} (got {args.n})")
    runs = run_cache(args, label=f"figure {args.n}")
    cases = figure_cases(args.n)
    n_grid = figures.grid_cases(args.n)
    _print_plan(f"figure {args.n}", runs, cases, jobs=args.jobs, grid_cases=n_grid)
    if not cases and not n_grid and (args.cache or args.preset != "fast"):
        print(f"alefsi: warning: figure {args.n} is theory-only: --preset and --cache are ignored",
              file=sys.stderr)
    if args.dry_run:
        return 0
    if not _prefetch(runs, cases, jobs=args.jobs):
        return 1
    for p in figures.render(args.n, args.out, runs, theory=args.theory, solid=runs.solid):
        print(p)
    return 0


def _check(args) -> None:
    if args.check and args.preset not in JUSTIFIED_BOUNDS:
        raise CLIError(f"--check: no justified bounds for preset {args.preset} (measured for "
                       f"{', '.join(sorted(JUSTIFIED_BOUNDS))})")


def _many(args) -> int | None:
    """--tasks, --task I, --emit-jobs, --engine mpi: the exit code when one of them decides the
    command, None when the reproduction goes on in this process."""
    modes = [m for m, given in (("tasks", args.tasks), ("task", args.task is not None),
                                ("emit_jobs", args.emit_jobs is not None)) if given]   # --task 0 too
    if len(modes) > 1:
        raise CLIError(f"give one of --tasks, --task, --emit-jobs (got {', '.join('--' + m.replace('_', '-') for m in modes)})")
    if args.ranks_per_task < 1:
        raise CLIError(f"--ranks-per-task must be >= 1 (got {args.ranks_per_task})")
    if (args.ranks_per_task != 1 or args.container) and not args.emit_jobs:
        raise CLIError("--ranks-per-task and --container are for --emit-jobs")
    if args.container and not os.path.isfile(os.path.expanduser(args.container)):
        print(f"alefsi: warning: --container {args.container} is not a file on this machine: the "
              f"jobs will need it at that path where they run", file=sys.stderr)
    if args.engine == "mpi" and modes:
        raise CLIError("--engine mpi draws the figures after computing every task: drop "
                       + " ".join("--" + m.replace("_", "-") for m in modes))
    tasks = plan_tasks(args.quick)
    if args.tasks:
        runs = run_cache(args, label="reproduce")
        for i, t in enumerate(tasks):
            print(f"{i}: {t.label}{' (cached)' if runs.task_done(t) else ''}")
        print(len(tasks))
        return 0
    if args.task is not None:
        if not 0 <= args.task < len(tasks):
            n = len(tasks)
            raise CLIError(f"--task must lie in 0..{n - 1} (the plan has {n} task{'s' * (n != 1)}; "
                           f"--tasks lists them)")
        runs = run_cache(args, label=f"reproduce task {args.task}")
        t = tasks[args.task]
        runs.say(f"task {args.task}: {t.label}{' (cached)' if runs.task_done(t) else ''}")
        runs.compute_task(t, mpi=launcher.ranks() > 1)
        return 0
    if args.emit_jobs:
        for path in write_jobs(args, len(tasks)):
            print(path)
        return 0
    return None


def _passed_on(args) -> list:
    """The reproduce flags a job script repeats (what the plan and the cache depend on)."""
    out = ["--quick" if args.quick else "--all", "--preset", args.preset,
           "--out", str(Path(args.out).resolve())]            # jobs start in other folders
    if args.cache is not None:
        out += ["--cache", str(Path(args.cache).expanduser().resolve())]
    for flag in ("theory", "solid"):
        if getattr(args, flag) is not None:
            out += [f"--{flag}", getattr(args, flag)]
    return out


def write_jobs(args, n: int) -> list:
    """OUT/jobs/reproduce.sbatch (the job array, one --task each), figures.sbatch (the figures and
    report.html once every task is cached) and submit.sh (both, the second after the first)."""
    import shlex
    d = inputs.output_dir(Path(args.out) / "jobs", "--out")
    flags = " ".join(shlex.quote(a) for a in _passed_on(args))
    run = "alefsi" if args.container is None else f"apptainer exec {shlex.quote(args.container)} alefsi"
    k = args.ranks_per_task
    head = ["#!/bin/bash", "# written by `alefsi reproduce --emit-jobs slurm` (docs/cluster.md)"]
    array = head + ["#SBATCH --job-name=alefsi-tasks", f"#SBATCH --array=0-{n - 1}",
                    f"#SBATCH --ntasks={k}", "#SBATCH --output=alefsi-task-%a.out", "set -euo pipefail",
                    f"srun -n {k} {run} reproduce {flags} --task $SLURM_ARRAY_TASK_ID"]
    figs = head + ["#SBATCH --job-name=alefsi-figures", "#SBATCH --ntasks=1",
                   "#SBATCH --output=alefsi-figures.out", "set -euo pipefail",
                   f"{run} reproduce {flags}"]
    submit = ["#!/bin/bash", "# submit the task array, then the figures once every task succeeded",
              "set -euo pipefail", 'cd "$(dirname "$0")"',
              "jid=$(sbatch --parsable reproduce.sbatch)",
              'sbatch --dependency=afterok:"${jid%%;*}" figures.sbatch']
    out, texts = [], {"reproduce.sbatch": array, "figures.sbatch": figs, "submit.sh": submit}
    for name, lines in texts.items():             # nothing a user edited is replaced
        path = d / name
        if path.exists() and path.read_text() != "\n".join(lines) + "\n":
            raise CLIError(f"{path} exists and differs from the script this command writes "
                           f"(edited, or other flags?): remove it to write it again")
    for name, lines in texts.items():
        path = d / name
        write_bytes_atomic(path, ("\n".join(lines) + "\n").encode())
        path.chmod(0o755)
        out.append(path)
    return out


def _reproduce_mpi(args, runs, tasks) -> int:
    """--engine mpi: rank 0 schedules every task on the other ranks, then draws (the workers return
    0 once rank 0 is done)."""
    res = mpi_root(lambda pool: runs.run_tasks_mpi(tasks, pool))
    if res is None:
        return 0
    failed = [(t, e) for t, e in res if e is not None]
    for t, e in failed:
        print(f"alefsi: {t.label} failed: {e}", file=sys.stderr)
    return 1 if failed else None


def cmd_reproduce(args) -> int:
    t0 = time.perf_counter()
    _check(args)
    code = _many(args)
    if code is not None:
        return code
    runs = run_cache(args, label="reproduce")
    if args.engine == "mpi" and not args.dry_run:
        code = _reproduce_mpi(args, runs, plan_tasks(args.quick))
        if code is not None:
            return code
    todo, needed = figures_to_draw(args.quick)
    counts = {}
    for n in ([] if args.quick else todo):
        for m, k in figures.grid_cases(n).items():
            counts[m] = counts.get(m, 0) + k
    _print_plan("reproduce", runs, needed, jobs=args.jobs, grid_cases=counts)
    if args.dry_run:
        return 0
    if not _prefetch(runs, needed, jobs=args.jobs):
        return 1
    made, timings = render_all(todo, args.out, runs, theory=args.theory, solid=runs.solid,
                               quick=args.quick)
    rows, summaries = runs_rows(runs, args.quick)
    if rows:
        print(rmse_table(rows))
    report = write_report(Path(args.out) / "report.html", args=args, figure_files=timings, rows=rows,
                          summaries=summaries, wall=time.perf_counter() - t0)
    print(f"reproduce: {len(made)} files and {report.name} in {args.out}, {len(runs.computed)} "
          f"simulations computed, {len(runs.reused)} reused, {time.perf_counter() - t0:.1f} s")
    bad = [r for r in rows if r["within"] is False]
    if args.check and bad:
        print(f"alefsi: check failed: {len(bad)} quantities outside the bounds justified for preset "
              f"{args.preset}: " + "; ".join(f"{r['run']} {r['key']} = {r['rmse']:.4f} > {r['bound']:g}"
                                              for r in bad), file=sys.stderr)
        return 1
    return 0


def add_figure_parsers(sub):
    f = sub.add_parser("figure", help="render one figure of the paper (PNG, PDF, CSV)")
    f.add_argument("n", type=int, help="figure number")
    r = sub.add_parser("reproduce", help="render the paper's figures; simulations are cached and "
                                         "reused; writes report.html")
    g = r.add_mutually_exclusive_group()
    g.add_argument("--all", action="store_true", help="every figure (default)")
    g.add_argument("--quick", action="store_true",
                   help="theory figures + one simulation (Wo=2, gamma=1) with its RMSE table")
    r.add_argument("--check", action="store_true",
                   help="exit 1 when an RMSE is outside the bound justified for the preset")
    c = r.add_argument_group("many machines (docs/cluster.md)")
    c.add_argument("--tasks", action="store_true",
                   help="list the independent computations of the plan (simulations, perturbation "
                        "grids) and print how many there are, alone on the last line")
    c.add_argument("--task", type=int, default=None, metavar="I",
                   help="compute only the I-th (from 0) into the run cache, then stop (a job "
                        "array's element; under srun -n k its k ranks share it)")
    c.add_argument("--engine", choices=list(ENGINES), default="local",
                   help="local (default) or mpi: under `mpiexec -n N`, rank 0 schedules the tasks on "
                        "N-1 ranks, then draws the figures")
    c.add_argument("--emit-jobs", choices=["slurm"], default=None,
                   help="write OUT/jobs/reproduce.sbatch (a job array of --task), figures.sbatch (the "
                        "figures, after the array) and submit.sh, then stop")
    c.add_argument("--ranks-per-task", type=int, default=1, metavar="K",
                   help="--emit-jobs: MPI ranks of each task (srun -n K)")
    c.add_argument("--container", default=None, metavar="SIF",
                   help="--emit-jobs: run alefsi inside this Apptainer/Singularity image")
    for q in (f, r):
        q.add_argument("--jobs", type=int, default=1,
                       help="processes: simulations and frequency-domain grids run in parallel")
        q.add_argument("--preset", default="fast",
                       help="numerics preset of the simulations (default: fast)")
        q.add_argument("--out", default="out", help="output folder (default ./out)")
        q.add_argument("--cache", default=None, help="run cache folder (default OUT/runs)")
        q.add_argument("--dry-run", action="store_true",
                       help="list the simulations it would compute (and the cached ones) with a time "
                            "estimate, then stop")
        q.add_argument("--theory", choices=["paper", "published-script"], default=None,
                       help="theory curves: the paper's equations or the published script's (no "
                            "vartheta term); default: each figure's, as the paper shows it "
                            "(runs/figNN.toml [variant])")
        q.add_argument("--solid", choices=["neohookean", "svk"], default=None,
                       help="solid law of the simulations (default: the figures' own, neohookean)")
    f.set_defaults(func=cmd_figure)
    r.set_defaults(func=cmd_reproduce)
