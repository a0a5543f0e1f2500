"""What `figure N` / `reproduce` will compute, how long it should take, and the Slurm scripts of a
reproduction as a job array.

    estimate_seconds(preset, numerics)  a documented per-step cost of a preset x its steps
    describe_plan(...)                  the simulations to compute and the cached ones, with the estimate
    task_seconds(task, ...)             the estimate of one task of the plan (a run or a grid)
    slurm_time(seconds)                 a job's time limit: the estimate with a margin, as Slurm writes it
    slurm_scripts(...)                  reproduce.sbatch (the array), figures.sbatch, submit.sh

The per-step costs are the measurements documented in docs/simulation.md (2-core development
machine, warm form cache); they are estimates for planning, not claims about another machine.
"""
from __future__ import annotations

from alefsi.config.methods import METHODS
from alefsi.output.progress import fmt_duration

__all__ = ["SECONDS_PER_STEP", "SETUP_SECONDS", "FIRST_COMPILE_SECONDS", "GRID_SECONDS", "case_seconds",
           "estimate_seconds", "describe_plan", "task_seconds", "slurm_time", "slurm_scripts",
           "SLURM_MARGIN", "SRUN_MPI_DEFAULT", "FIGURES_TIME", "SLURM_OWN"]

# the time domain's cost per step by preset, and each frequency-domain method's cost per case of a
# grid: the method registry's (alefsi.config.methods: `cost`, with where each was measured)
SECONDS_PER_STEP = METHODS["time"].cost[1]
SETUP_SECONDS = 2.0         # mesh, forms (warm cache), probe, sampling operators of a ~1e4-cell case
FIRST_COMPILE_SECONDS = 15.0
GRID_SECONDS = {name: m.cost[1] for name, m in METHODS.items() if m.cost[0] == "case"}
# harmonic balance's cost per case grows with beta (continuation, more GMRES iterations):
# the registry's cost x (1 + (beta/HB_COST_BETA)^4), fitted to the mean wall time per case of Fig.
# 15's grids on 2 processes (graded mesh: 9.5, 13.8, 27.6, 101 s at beta 0.1, 0.15, 0.2, 0.25; the
# fit 7, 16, 41, 93 s; docs/harmonic-balance.md, Fig. 15)
HB_COST_BETA = 0.12


def case_seconds(method: str, beta: float = None) -> float:
    """The estimate of one case of a `method` grid at `beta` (GRID_SECONDS; harmonic balance
    scaled by HB_COST_BETA)."""
    each = GRID_SECONDS[method][0]
    if method == "harmonic-balance" and beta is not None:
        each *= 1.0 + (float(beta) / HB_COST_BETA) ** 4
    return each


def estimate_seconds(preset_name: str, numerics) -> tuple:
    """(seconds, how) for one simulation of a named preset: setup + its maximum number of steps x
    the documented cost per step; (None, why) for a preset without a measurement."""
    if preset_name not in SECONDS_PER_STEP:
        return None, f"no measured cost for preset {preset_name!r}"
    per, src = SECONDS_PER_STEP[preset_name]
    n = numerics.n_steps
    bound = "at most " if numerics.stop_tol is not None else ""
    return SETUP_SECONDS + n * per, f"{bound}{n} steps x {per:g} s ({src})"


def describe_plan(what: str, to_compute: list, cached: list, preset_name: str, numerics,
                  jobs: int = 1, grid_cases: dict = None) -> list:
    """Lines saying which simulations `what` will compute, which are cached, and how long;
    `grid_cases` {method: (cases to compute, cases in all, their estimated seconds: case_seconds)}
    of the frequency-domain grids (the cached cases counted out; `jobs` processes share a grid's
    gamma values, which the estimate does not count on)."""
    lines = []
    procs = f"; {jobs} processes" if jobs > 1 else ""
    grid = []
    for m, (n, total, seconds) in (grid_cases or {}).items():
        if not total:
            continue
        fitted = seconds > 1.01 * n * GRID_SECONDS[m][0]           # harmonic balance at large beta
        each = ("more at larger beta (a fit to the mean case; the slowest took 3x)" if fitted
                else f"about {GRID_SECONDS[m][0]:g} s each")
        time_ = (f"about {fmt_duration(seconds)} in one process" if fitted
                 else f"{fmt_duration(seconds)} at most")
        cached_n = f", {total - n} cached" if n < total else ""
        grid.append(f"{what}: {total} {GRID_SECONDS[m][1]}: {n} to compute{cached_n}"
                    + (f", {each}: {time_}{procs}" if n else ""))
    if not to_compute and not cached:
        return grid or [f"{what}: theory only, no simulation"]
    case = lambda c: f"Wo={c[0]:g} gamma={c[1]:g}"                     # noqa: E731
    lines.append(f"{what}: {len(to_compute) + len(cached)} simulations (preset {preset_name}): "
                 f"{len(to_compute)} to compute, {len(cached)} cached")
    if to_compute:
        lines.append("  to compute: " + ", ".join(case(c) for c in to_compute))
        each, how = estimate_seconds(preset_name, numerics)
        if each is None:
            lines.append(f"  time: unknown ({how})")
        else:
            total = each * -(-len(to_compute) // max(jobs, 1))
            lines.append(f"  estimated {fmt_duration(total)} ({fmt_duration(each)} each: {how}; "
                         f"{max(jobs, 1)} at a time; +{FIRST_COMPILE_SECONDS:g} s if the forms "
                         f"were never compiled on this machine)")
    if cached:
        lines.append("  cached: " + ", ".join(case(c) for c in cached))
    return lines + grid


# ------------------------------------------------------------------------- Slurm
SLURM_MARGIN = (1.5, 600.0)     # a job's time limit: 1.5 x the estimate + 10 min (then whole 5 min)
SRUN_MPI_DEFAULT = "pmix"       # srun --mpi: Open MPI 4.1 (Debian 12, the container) speaks PMIx
FIGURES_TIME = 600.0            # the figures job: drawing and report.html from the cache (minutes)
SLURM_OWN = ("array", "job-name", "output", "error", "dependency", "ntasks")   # the scripts set these


def task_seconds(task, preset_name: str, numerics) -> float | None:
    """The estimate of one task of the plan (None without a measured cost): a simulation: setup +
    its maximum steps x the preset's cost per step (on one rank: an upper bound for k); a grid:
    its cases x the cost of one (one process: an upper bound); + the first compilation."""
    if task.kind == "simulation":
        each, _ = estimate_seconds(preset_name, numerics)
        return None if each is None else each + FIRST_COMPILE_SECONDS
    n = len(task.grid["Wos"]) * len(task.grid["gammas"])
    return n * case_seconds(task.grid.get("method", "perturbation"), task.grid.get("beta")) + \
        SETUP_SECONDS + FIRST_COMPILE_SECONDS


def slurm_time(seconds: float) -> str:
    """A Slurm time limit for a job estimated at `seconds`: with SLURM_MARGIN, in whole 5 minutes,
    written [D-]HH:MM:SS."""
    factor, extra = SLURM_MARGIN
    s = int(-(-(factor * seconds + extra) // 300) * 300)
    d, rem = divmod(s, 86400)
    h, rem = divmod(rem, 3600)
    return (f"{d}-" if d else "") + f"{h:02d}:{rem // 60:02d}:00"


def _directives(options: dict) -> list:
    return [f"#SBATCH --{k}={v}" for k, v in options.items()]


def slurm_scripts(*, command: str, flags: str, figure_flags: str, n_tasks: int, times: list, ranks: int,
                  cpus: int, jobs_dir: str, options: dict, template: list, srun_mpi: str) -> dict:
    """{file name: [lines]} of a reproduction as Slurm jobs.  command: the absolute alefsi (or
    `apptainer exec SIF /path/alefsi`); flags: the reproduce flags of a task (what the plan and
    the cache depend on); figure_flags: the figures job's (drawing too: --theory, --check); times: each
    task's time limit (None: unknown); options: site options {key: value} (--partition,
    --account, --sbatch-option; a `time` there replaces the estimates); template: lines of a site
    template (#SBATCH lines go among ours, the others run before the command)."""
    head = ["#!/bin/bash", "# written by `alefsi reproduce --emit-jobs slurm` (docs/cluster.md); "
            "regenerate with --overwrite"]
    site = [ln for ln in template if ln.startswith("#SBATCH")]
    setup = [ln for ln in template if not ln.startswith("#SBATCH")]
    user_time = "time" in options
    known = [t for t in times if t is not None]
    array_time = {} if user_time or not known else {"time": max(known)}
    cpu = {} if "cpus-per-task" in options else {"cpus-per-task": cpus}
    array = head + [
        "#SBATCH --job-name=alefsi-tasks", f"#SBATCH --array=0-{n_tasks - 1}", f"#SBATCH --ntasks={ranks}",
        *_directives({**cpu, **array_time, **options}), *site,
        f"#SBATCH --output={jobs_dir}/%x-%A_%a.out",
        *(["# --time: the longest task's estimate with a margin (submit.sh gives each task its own)"]
          if array_time else []),
        *([] if "mem" in options else ["# memory: the site's default (add --sbatch-option mem=...)"]),
        "# a task stopped at its limit (SIGTERM) resumes from its checkpoint when resubmitted:",
        "# sbatch --array=I reproduce.sbatch",
        "set -euo pipefail", *setup,
        f"srun --mpi={srun_mpi} -n {ranks} {command} reproduce {flags} --task \"$SLURM_ARRAY_TASK_ID\""]
    figs = head + [
        "#SBATCH --job-name=alefsi-figures", "#SBATCH --ntasks=1",
        *_directives({"cpus-per-task": 1, **({} if user_time else {"time": slurm_time(FIGURES_TIME)}),
                      **options}), *site,
        f"#SBATCH --output={jobs_dir}/%x-%j.out",
        "# after every element of the array has ended (afterany): draws from the cache only; a",
        "# task that is not complete there is listed (resubmit it) and the job fails",
        "set -euo pipefail", *setup,
        f"{command} reproduce {figure_flags} --cached-only"]
    submit = ["#!/bin/bash", "# submit the task array (each task with its own time limit), then the figures "
              "once every element has ended", "set -euo pipefail", 'cd "$(dirname "$0")"']
    groups = []                                           # consecutive tasks of one time limit
    for i, t in enumerate(times):
        if groups and groups[-1][2] == t:
            groups[-1][1] = i
        else:
            groups.append([i, i, t])
    if user_time or not known:
        groups = [[0, n_tasks - 1, None]]
    ids = []
    for k, (a, b, t) in enumerate(groups):
        limit = f" --time={t}" if t is not None else ""
        submit += [f"a{k}=$(sbatch --parsable --array={a}-{b}{limit} reproduce.sbatch)",
                   f'a{k}="${{a{k}%%;*}}"',
                   f'echo "tasks {a}-{b}: job $a{k}"']
        ids.append(f"$a{k}")
    submit += [f"f=$(sbatch --parsable --dependency=afterany:{':'.join(ids)} figures.sbatch)",
               'echo "figures (after every task has ended): job ${f%%;*}"']
    return {"reproduce.sbatch": array, "figures.sbatch": figs, "submit.sh": submit}
