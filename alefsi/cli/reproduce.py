"""`alefsi figure N` and `alefsi reproduce`: the plan, the cached simulations, the figures, the RMSE
table against the paper's claims (with `--check`), and report.html.

Before any simulation both commands print what they will compute (and what is cached) with a time
estimate (alefsi.pipeline.plan); `--dry-run` stops there.  The table names, per quantity, the
restriction we use, the paper's stated value and that the paper's restriction is unknown; `--check`
makes the exit status 1 when a quantity is outside the bound we can justify for the preset
(alefsi.data.compare.JUSTIFIED_BOUNDS).  No dolfin import until a simulation is computed.
"""
from __future__ import annotations

import contextlib
import os
import re
import sys
import time
from pathlib import Path

from alefsi import figures
from alefsi.config import launcher
from alefsi.config.presets import PRESETS, preset
from alefsi.data.compare import JUSTIFIED_BOUNDS
from alefsi.errors import CLIError
from alefsi.output.rundir import FULL, write_bytes_atomic
from alefsi.pipeline.executors import ENGINES, mpi_root
from alefsi.pipeline.plan import (
    SLURM_OWN,
    SRUN_MPI_DEFAULT,
    case_seconds,
    describe_plan,
    slurm_scripts,
    slurm_time,
    task_seconds,
)
from alefsi.pipeline.report import write_report
from alefsi.pipeline.reproduce import (
    figure_cases,
    figure_tasks,
    figures_to_draw,
    plan_tasks,
    render_all,
    rmse_table,
    runs_rows,
)
from alefsi.pipeline.runcache import RunCache, SimulationFailed

from . import inputs
from .exitcodes import given

CONTAINER_ALEFSI = "/opt/venv/bin/alefsi"      # the alefsi of the image the Dockerfile builds

__all__ = ["add_figure_parsers", "run_cache", "cmd_figure", "cmd_reproduce"]


def run_cache(args, label: str, create: bool = True) -> RunCache:
    """The RunCache of --cache (default OUT/runs) for --preset, every flag checked first; create:
    make (and probe) the output folders (not for a listing or --dry-run)."""
    if args.preset not in PRESETS:
        raise CLIError(f"--preset must be one of {', '.join(sorted(PRESETS))} (got {args.preset!r})")
    inputs.jobs_count(args.jobs)
    dry = getattr(args, "dry_run", False) or not create
    args.out = inputs.output_dir(args.out, "--out", args.new_folders) if not dry else inputs.path_of(args.out, "--out")
    cache = inputs.path_of(args.cache, "--cache") if args.cache is not None else args.out / "runs"
    if args.cache is not None and not dry:
        inputs.output_dir(cache, "--cache", args.new_folders)
    return RunCache(cache, preset=args.preset, label=label, solid=getattr(args, "solid", None) or
                    "neohookean", jobs=args.jobs)


def _print_plan(what, runs, cases, jobs: int = 1, numbers=()) -> None:
    todo, cached = runs.plan(cases)
    for line in describe_plan(what, todo, cached, runs.preset, preset(runs.preset), jobs=jobs,
                              grid_cases=_grid_counts(runs, numbers)):
        print(line, flush=True)


def _grid_counts(runs, numbers) -> dict:
    """{method: (cases to compute, cases in all, their estimated seconds)} of the grids of figures
    `numbers` (each grid once; the cached cases counted out; alefsi.pipeline.plan.case_seconds)."""
    counts, seen = {}, []
    for n in numbers:
        for g in figures.grids(n):
            if g in seen:
                continue
            seen.append(g)
            done, total = runs.grid_status(**g)
            m = g.get("method", "perturbation")
            a, b, c = counts.get(m, (0, 0, 0.0))
            counts[m] = (a + total - done, b + total, c + (total - done) * case_seconds(m, g.get("beta")))
    return counts


def _not_cached(runs, tasks) -> list:
    """'I (what: state)' of the tasks [(I, task)] that are not complete in the cache."""
    return [f"{i} ({t.label}: {state})" for i, t in tasks if (state := runs.task_state(t))]


def _incomplete(what: str, notes) -> None:
    for note in notes:
        print(f"alefsi: warning: {what} is drawn from incomplete data: {note}", file=sys.stderr)


@contextlib.contextmanager
def _cache_kept(runs):
    """A write error while drawing (a full disk) says that the run cache keeps every run: drawing
    again computes nothing."""
    try:
        yield
    except OSError as exc:
        if exc.errno not in FULL:
            raise
        exc.kept = (f"{getattr(exc, 'kept', None) or 'not written'}; the run cache {runs.root} keeps "
                    f"every computed run: free space and run the command again (it computes nothing)")
        raise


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
    cases = figure_cases(args.n)
    if not cases and not figures.grids(args.n):
        ignored = [given(args)[k] for k in ("preset", "cache", "jobs", "solid", "cached_only")
                   if k in given(args)]
        if ignored:
            raise CLIError(f"figure {args.n} is theory-only: {', '.join(ignored)} "
                           f"{'does' if len(ignored) == 1 else 'do'} nothing for it; drop "
                           f"{'it' if len(ignored) == 1 else 'them'}")
    runs = run_cache(args, label=f"figure {args.n}")
    what = f"figure {args.n}"
    _print_plan(what, runs, cases, jobs=args.jobs, numbers=[args.n])
    if args.dry_run:
        return 0
    if args.cached_only:
        missing = _not_cached(runs, list(enumerate(figure_tasks(args.n))))
        if missing:
            print(f"alefsi: {what} --cached-only failed: not complete in the cache {runs.root}: "
                  f"{'; '.join(m.split(' ', 1)[1].strip('()') for m in missing)}; drop --cached-only "
                  f"to compute {'it' if len(missing) == 1 else 'them'}", file=sys.stderr)
            return 1
    if not _prefetch(runs, cases, jobs=args.jobs):
        return 1
    with _cache_kept(runs):
        files = figures.render(args.n, args.out, runs, theory=args.theory, solid=runs.solid)
    for p in files:
        print(p)
    if runs.notes:
        print(f"alefsi: {what} failed: it is drawn from incomplete data: {'; '.join(runs.notes)}",
              file=sys.stderr)
        return 1
    return 0


def _check(args) -> None:
    if args.check and args.preset not in JUSTIFIED_BOUNDS:
        raise CLIError(f"--check: no justified bounds for preset {args.preset} (measured for "
                       f"{', '.join(sorted(JUSTIFIED_BOUNDS))})")


_SLURM_FLAGS = ("ranks_per_task", "container", "partition", "account", "sbatch_option", "sbatch_template",
                "srun_mpi", "overwrite")


def _modes(args) -> list:
    return [m for m, on in (("--tasks", args.tasks), ("--task", args.task is not None),
                            ("--emit-jobs", args.emit_jobs is not None)) if on]   # --task 0 too


def _refuse_ignored(args, modes) -> None:
    """Every flag the chosen mode does nothing with is an error saying so."""
    g = given(args)
    mode = modes[0] if modes else None
    if mode != "--emit-jobs":
        slurm = [g[k] for k in _SLURM_FLAGS if k in g]
        if slurm:
            raise CLIError(f"{', '.join(slurm)} {'is' if len(slurm) == 1 else 'are'} for --emit-jobs")
    if mode is None:
        return
    drop = {"--tasks": ("dry_run", "check", "theory", "jobs", "cached_only"),
            "--task": ("dry_run", "check", "theory", "cached_only"),
            "--emit-jobs": ("dry_run", "cached_only")}[mode]
    bad = [g[k] for k in drop if k in g]
    if bad:
        raise CLIError(f"{', '.join(bad)} {'does' if len(bad) == 1 else 'do'} nothing with {mode}: "
                       f"drop {'it' if len(bad) == 1 else 'them'}")


def _many(args) -> int | None:
    """--tasks, --task I, --emit-jobs, --engine mpi: the exit code when one of them decides the
    command, None when the reproduction goes on in this process."""
    modes = _modes(args)
    if len(modes) > 1:
        raise CLIError(f"give one of --tasks, --task, --emit-jobs (got {', '.join(modes)})")
    _refuse_ignored(args, modes)
    if args.ranks_per_task < 1:
        raise CLIError(f"--ranks-per-task must be >= 1 (got {args.ranks_per_task})")
    if args.engine == "mpi" and modes:
        raise CLIError("--engine mpi draws the figures after computing every task: drop " + " ".join(modes))
    tasks = plan_tasks(args.quick)
    if args.tasks:
        runs = run_cache(args, label="reproduce", create=False)        # a listing makes no folder
        for i, t in enumerate(tasks):
            state = runs.task_state(t)
            print(f"{i}: {t.label} ({state or 'cached'})")
        print(len(tasks))
        return 0
    if args.task is not None:
        if not 0 <= args.task < len(tasks):
            n = len(tasks)
            raise CLIError(f"--task must lie in 0..{n - 1} (the plan has {n} task{'s' * (n != 1)}; "
                           f"--tasks lists them)")
        runs = run_cache(args, label=f"reproduce task {args.task}")
        t = tasks[args.task]
        state = runs.task_state(t)
        runs.say(f"task {args.task}: {t.label} ({state or 'cached'})")
        runs.compute_task(t, mpi=launcher.ranks() > 1)
        if runs.notes:
            print(f"alefsi: task {args.task} failed in part: {'; '.join(runs.notes)}", file=sys.stderr)
            return 1
        return 0
    if args.emit_jobs:
        for path in write_jobs(args, tasks):
            print(path)
        return 0
    return None


def _passed_on(args) -> list:
    """The reproduce flags a task repeats (what the plan and the cache depend on, and --jobs)."""
    out = ["--quick" if args.quick else "--all", "--preset", args.preset,
           "--out", str(Path(args.out).resolve())]            # jobs start in other folders
    if args.cache is not None:
        out += ["--cache", str(Path(args.cache).expanduser().resolve())]
    if args.solid is not None:
        out += ["--solid", args.solid]
    if "jobs" in given(args):
        out += ["--jobs", str(args.jobs)]
    return out


def _figure_flags(args) -> list:
    """The figures job's flags: a task's (without --jobs: drawing is one process), --theory, --check."""
    out = [a for a in _passed_on(args)]
    if "--jobs" in out:
        i = out.index("--jobs")
        del out[i:i + 2]
    if args.theory is not None:
        out += ["--theory", args.theory]
    return out + (["--check"] if args.check else [])


def _alefsi_command(container) -> str:
    """How a job calls this alefsi: its absolute path (a job's PATH need not hold the venv), or
    the alefsi inside the Apptainer image."""
    import shlex
    if container is not None:
        return f"apptainer exec {shlex.quote(container)} {CONTAINER_ALEFSI}"
    me = Path(sys.argv[0]) if sys.argv and sys.argv[0] else None
    if me is not None and me.name == "alefsi" and me.is_file():
        return shlex.quote(os.path.abspath(me))
    beside = Path(sys.executable).parent / "alefsi"              # the console script of this venv
    if beside.is_file():
        return shlex.quote(os.path.abspath(beside))
    return f"{shlex.quote(os.path.abspath(sys.executable))} -m alefsi.cli"


_KEY = re.compile(r"^[a-z][a-z0-9-]*$")


def _site_options(args) -> dict:
    """{key: value} of --partition, --account and each --sbatch-option KEY=VALUE."""
    opts = {}
    pairs = [("partition", args.partition, "--partition"), ("account", args.account, "--account")]
    for text in args.sbatch_option or []:
        key, eq, value = text.partition("=")
        key = key.strip().lstrip("-")
        if not eq or not value.strip() or not _KEY.match(key):
            raise CLIError(f"--sbatch-option {text!r}: give KEY=VALUE, e.g. --sbatch-option mem=8G "
                           f"(an sbatch option without its dashes)")
        pairs.append((key, value.strip(), f"--sbatch-option {text}"))
    for key, value, flag in pairs:
        if value is None:
            continue
        if key in SLURM_OWN:
            raise CLIError(f"{flag}: the scripts set --{key} themselves")
        if key in opts:
            raise CLIError(f"{flag}: --{key} is given twice")
        if any(c in str(value) for c in "\n\r"):
            raise CLIError(f"{flag}: one line only")
        opts[key] = value
    return opts


def _template(path) -> list:
    """The lines of --sbatch-template (no shebang); its #SBATCH lines may not set ours."""
    if path is None:
        return []
    p = inputs.input_path(path, "--sbatch-template", kind="file")
    try:
        lines = [ln.rstrip("\n") for ln in p.read_text().splitlines()]
    except (OSError, UnicodeDecodeError) as exc:
        raise CLIError(f"--sbatch-template {p}: cannot read it ({exc})") from None
    lines = [ln for ln in lines if not ln.startswith("#!")]
    for k, ln in enumerate(lines, 1):
        m = re.match(r"#SBATCH\s+--?([A-Za-z-]+)", ln)
        if m and m.group(1) in SLURM_OWN:
            raise CLIError(f"--sbatch-template {p}, line {k}: the scripts set --{m.group(1)} themselves")
    return lines


def write_jobs(args, tasks) -> list:
    """OUT/jobs/reproduce.sbatch (the job array, one --task each), figures.sbatch (the figures and
    report.html from the cache once every element has ended; a task missing there is listed and
    the job fails) and submit.sh (the array with each task's time limit, then the figures)."""
    import shlex
    if not re.match(r"^[A-Za-z0-9_]+$", args.srun_mpi):
        raise CLIError(f"--srun-mpi {args.srun_mpi!r}: a plugin name as `srun --mpi=list` shows it "
                       f"(pmix, pmi2, none, ...)")
    if args.container and not os.path.isfile(os.path.expanduser(args.container)):
        print(f"alefsi: warning: --container {args.container} is not a file on this machine: the "
              f"jobs will need it at that path where they run", file=sys.stderr)
    options, template = _site_options(args), _template(args.sbatch_template)
    num = preset(args.preset, solid=args.solid) if args.solid else preset(args.preset)
    est = [task_seconds(t, args.preset, num) for t in tasks]
    if any(e is None for e in est) and "time" not in options:
        print(f"alefsi: warning: preset {args.preset} has no measured cost: its tasks get no --time "
              f"(the site's default applies); give --sbatch-option time=...", file=sys.stderr)
    d = inputs.output_dir(Path(args.out) / "jobs", "--out", args.new_folders)
    texts = slurm_scripts(command=_alefsi_command(args.container),
                          flags=" ".join(shlex.quote(a) for a in _passed_on(args)),
                          figure_flags=" ".join(shlex.quote(a) for a in _figure_flags(args)),
                          n_tasks=len(tasks), times=[None if e is None else slurm_time(e) for e in est],
                          ranks=args.ranks_per_task, cpus=args.jobs, jobs_dir=str(d.resolve()),
                          options=options, template=template, srun_mpi=args.srun_mpi)
    for name, lines in texts.items():             # nothing a user edited is replaced unasked
        path = d / name
        if not args.overwrite and path.exists() and path.read_text() != "\n".join(lines) + "\n":
            raise CLIError(f"{path} exists and differs from the script this command writes (edited, "
                           f"or other flags?): give --overwrite to write it again")
    out = []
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


def _cached_only(args, runs) -> int | None:
    """--cached-only: 1 (after one line listing them) when tasks of the plan are not complete in
    the cache; None when every one is."""
    missing = _not_cached(runs, list(enumerate(plan_tasks(args.quick))))
    if not missing:
        return None
    ids = ",".join(m.split(" ", 1)[0] for m in missing)
    print(f"alefsi: reproduce --cached-only failed: {len(missing)} of {len(plan_tasks(args.quick))} tasks are "
          f"not complete in the cache {runs.root}: {'; '.join(missing)}; compute them (`--task I`, "
          f"or on Slurm `sbatch --array={ids} {Path(args.out).resolve() / 'jobs' / 'reproduce.sbatch'}`) "
          f"or drop --cached-only", file=sys.stderr)
    return 1


def cmd_reproduce(args) -> int:
    t0 = time.perf_counter()
    _check(args)
    code = _many(args)
    if code is not None:
        return code
    runs = run_cache(args, label="reproduce")
    if args.cached_only and args.engine == "mpi":
        raise CLIError("--cached-only computes nothing: drop --engine mpi")
    if args.engine == "mpi" and not args.dry_run:
        code = _reproduce_mpi(args, runs, plan_tasks(args.quick))
        if code is not None:
            return code
    todo, needed = figures_to_draw(args.quick)
    _print_plan("reproduce", runs, needed, jobs=args.jobs, numbers=[] if args.quick else todo)
    if args.dry_run:
        return 0
    if args.cached_only and (code := _cached_only(args, runs)) is not None:
        return code
    if not _prefetch(runs, needed, jobs=args.jobs):
        return 1
    with _cache_kept(runs):
        made, timings = render_all(todo, args.out, runs, theory=args.theory, solid=runs.solid,
                                   quick=args.quick)
        rows, summaries = runs_rows(runs, args.quick)
        if rows:
            print(rmse_table(rows))
        _incomplete("a figure", runs.notes)
        report = write_report(Path(args.out) / "report.html", args=args, figure_files=timings, rows=rows,
                              summaries=summaries, wall=time.perf_counter() - t0, notes=runs.notes)
    print(f"reproduce: {len(made)} files and {report.name} in {args.out}, {len(runs.computed)} "
          f"simulations computed, {len(runs.reused)} reused, {time.perf_counter() - t0:.1f} s")
    bad = [r for r in rows if r["within"] is False]
    if args.check and (bad or runs.notes):
        what = [f"{len(bad)} quantities outside the bounds justified for preset {args.preset}: "
                + "; ".join(f"{r['run']} {r['key']} = {r['rmse']:.4f} > {r['bound']:g}" for r in bad)] \
            if bad else []
        what += [f"{len(runs.notes)} figure data set(s) incomplete (report.html says which)"] \
            if runs.notes else []
        print(f"alefsi: check failed: {'; '.join(what)}", file=sys.stderr)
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
    c.add_argument("--partition", default=None, help="--emit-jobs: #SBATCH --partition of every job")
    c.add_argument("--account", default=None, help="--emit-jobs: #SBATCH --account of every job")
    c.add_argument("--sbatch-option", action="append", default=None, metavar="KEY=VALUE",
                   help="--emit-jobs: one more #SBATCH --KEY=VALUE in every job (repeat it: mem=8G, "
                        "qos=normal, ...; time=... replaces the estimated limits)")
    c.add_argument("--sbatch-template", default=None, metavar="FILE",
                   help="--emit-jobs: a site's lines for every job: its #SBATCH lines go among ours, "
                        "the others (module load ...) run before alefsi")
    c.add_argument("--srun-mpi", default=SRUN_MPI_DEFAULT, metavar="PLUGIN",
                   help=f"--emit-jobs: srun --mpi=PLUGIN (default {SRUN_MPI_DEFAULT}: Open MPI 4.1 of "
                        f"Debian 12 and of the container speaks PMIx; `srun --mpi=list` shows your "
                        f"site's)")
    c.add_argument("--overwrite", action="store_true",
                   help="--emit-jobs: replace scripts that differ from what it writes (edited ones too)")
    r.add_argument("--cached-only", action="store_true",
                   help="compute nothing: the tasks not complete in the run cache are listed and the "
                        "command exits 1 (the figures job of --emit-jobs)")
    f.add_argument("--cached-only", action="store_true",
                   help="compute nothing: exit 1 naming what is not complete in the run cache")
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
