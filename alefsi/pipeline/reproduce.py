"""`alefsi figure N` and `alefsi reproduce`: the plan, the cached simulations, the figures, the RMSE
table against the paper's claims (with `--check`), and report.html.

Before any simulation both commands print what they will compute (and what is cached) with a time
estimate (alefsi.output.progress); `--dry-run` stops there.  The table names, per quantity, the restriction
we use, the paper's stated value and that the paper's restriction is unknown; `--check` makes the
exit status 1 when a quantity is outside the bound we can justify for the preset
(alefsi.data.compare.JUSTIFIED_BOUNDS).  No dolfin import until a simulation is computed.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

from alefsi.errors import CLIError

__all__ = ["QUICK_CASE", "run_cache", "cmd_figure", "cmd_reproduce", "rmse_table"]

QUICK_CASE = (2.0, 1.0)          # (Wo, gamma) of the one simulation in `reproduce --quick`


def run_cache(args, label: str):
    """The RunCache of --cache (default OUT/runs) for --preset, every flag checked first."""
    from alefsi.cli import inputs
    from alefsi.config.case import PRESETS
    from alefsi.figures import RunCache
    if args.preset not in PRESETS:
        raise CLIError(f"--preset must be one of {', '.join(sorted(PRESETS))} (got {args.preset!r})")
    inputs.jobs_count(args.jobs)
    if not getattr(args, "dry_run", False):
        inputs.output_dir(args.out, "--out")
    cache = Path(args.cache) if args.cache else Path(args.out) / "runs"
    if args.cache and not getattr(args, "dry_run", False):
        inputs.output_dir(cache, "--cache")
    return RunCache(cache, preset=args.preset, label=label, solid=getattr(args, "solid", None) or
                    "neohookean", jobs=args.jobs)


def _cases(n: int) -> list:
    from alefsi import figures
    mod = figures.module(n)
    return list(mod.simulation_cases(figures.load_spec(n))) if mod.NEEDS_SIMULATION else []


def _print_plan(what, runs, cases, jobs: int = 1, perturbation: int = 0) -> None:
    from alefsi.config.case import preset
    from alefsi.output.progress import describe_plan
    todo, cached = runs.plan(cases)
    for line in describe_plan(what, todo, cached, runs.preset, preset(runs.preset), jobs=jobs,
                              perturbation=perturbation):
        print(line, flush=True)


def _prefetch(runs, cases, jobs: int = 1) -> bool:
    """Compute the missing runs; False (after one line on stderr) when a simulation failed."""
    from alefsi.figures import SimulationFailed
    try:
        runs.prefetch(cases, jobs=jobs)
    except SimulationFailed as exc:
        print(f"alefsi: {exc}", file=sys.stderr)
        return False
    return True


def cmd_figure(args) -> int:
    from alefsi import figures
    if args.n not in figures.FIGURES:
        raise CLIError(f"figure must be one of {sorted(figures.FIGURES)} (got {args.n})")
    runs = run_cache(args, label=f"figure {args.n}")
    cases = _cases(args.n)
    n_pert = figures.perturbation_count(args.n)
    _print_plan(f"figure {args.n}", runs, cases, jobs=args.jobs, perturbation=n_pert)
    if not cases and not n_pert and (args.cache or args.preset != "fast"):
        print(f"alefsi: warning: figure {args.n} is theory-only: --preset and --cache are ignored",
              file=sys.stderr)
    if args.dry_run:
        return 0
    if not _prefetch(runs, cases, jobs=args.jobs):
        return 1
    for p in figures.render(args.n, args.out, runs, theory=args.theory, solid=runs.solid):
        print(p)
    return 0


def rmse_table(rows: list) -> str:
    """The markdown table of alefsi.data.compare.claim_rows rows, with the notes on the paper's claims
    and the sources of our bounds once below it."""
    lines = ["| run | quantity | our restriction | RMSE | paper | our bound | within |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        bound = "-" if r["bound"] is None else f"{r['bound']:g}"
        within = "not checked" if r["within"] is None else ("yes" if r["within"] else "NO")
        lines.append(f"| {r['run']} | {r['quantity']} | {r['restriction']} | {r['rmse']:.4f} | "
                     f"~{r['paper']:g} ({r['paper_where']}; {r['paper_restriction']}) | {bound} | "
                     f"{within} |")
    notes = dict.fromkeys(f"{r['paper_where']}: {r['paper_note']}" for r in rows)
    bounds = dict.fromkeys(f"{r['key']} <= {r['bound']:g}: {r['bound_source']}" for r in rows
                           if r["bound"] is not None)
    lines.append("The paper gives one 'maximum RMSE ~ x across all simulations shown' per figure and "
                 "never says over which stations or phases; " + "; ".join(notes) + ".")
    lines.append("Our bounds (what correct runs of this preset measured): "
                 + ("; ".join(bounds) if bounds else "none for this preset (nothing checked)") + ".")
    return "\n".join(lines)


def _label(d: Path, preset_name: str) -> str:
    """'Wo2_gamma1' of the cache folder 'Wo2_gamma1_fast_<key>'."""
    return d.name.split(f"_{preset_name}_")[0]


def _runs_rows(args, runs) -> tuple:
    """(claim rows, run summaries) of the simulations the reproduction used."""
    from alefsi import figures
    from alefsi.data.compare import claim_rows
    if args.quick:
        res = runs.get(*QUICK_CASE)
        dirs = [Path(res["run_dir"])]
    else:
        dirs = list(dict.fromkeys(runs.computed + runs.reused))
    summaries = [(d, figures.load_run(d)) for d in dirs]
    rows = [r for d, s in summaries
            for r in claim_rows(_label(d, args.preset), s.get("rmse", {}), args.preset)]
    return rows, summaries


def _check(args) -> None:
    from alefsi.data.compare import JUSTIFIED_BOUNDS
    if args.check and args.preset not in JUSTIFIED_BOUNDS:
        raise CLIError(f"--check: no justified bounds for preset {args.preset} (measured for "
                       f"{', '.join(sorted(JUSTIFIED_BOUNDS))})")


def _render_all(args, runs, todo) -> tuple:
    """Render the figures: (files, [(n, files, seconds)])."""
    from alefsi import figures
    made, timings = [], []
    for n in todo:
        t = time.perf_counter()
        files = figures.render(n, args.out, None if args.quick else runs, theory=args.theory,
                               solid=runs.solid)
        made += files
        timings.append((n, files, time.perf_counter() - t))
        print(f"figure {n}: {', '.join(p.name for p in files)} ({timings[-1][2]:.1f} s)")
    return made, timings


def cmd_reproduce(args) -> int:
    from alefsi import figures
    t0 = time.perf_counter()
    _check(args)
    runs = run_cache(args, label="reproduce")
    todo = sorted(figures.FIGURES)
    if args.quick:
        todo = [n for n in todo if not figures.module(n).NEEDS_SIMULATION or n == 3]
        needed = [QUICK_CASE]
    else:
        needed = [c for n in todo for c in _cases(n)]
    _print_plan("reproduce", runs, needed, jobs=args.jobs,
                perturbation=0 if args.quick else sum(figures.perturbation_count(n) for n in todo))
    if args.dry_run:
        return 0
    if not _prefetch(runs, needed, jobs=args.jobs):
        return 1
    made, timings = _render_all(args, runs, todo)
    rows, summaries = _runs_rows(args, runs)
    if rows:
        print(rmse_table(rows))
    from .report import write_report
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
