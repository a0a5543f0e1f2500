"""The reproduction of the paper's figures: which simulations each figure needs, drawing them from
the run cache, and the RMSE table against the paper's claims and our bounds
(alefsi.data.compare.JUSTIFIED_BOUNDS).  The commands around it are alefsi.cli.reproduce.
No dolfin import until a simulation is computed.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from alefsi import figures
from alefsi.data.compare import claim_rows
from alefsi.output.rundir import load_run

__all__ = ["QUICK_CASE", "QUICK_FIGURE", "Task", "plan_tasks", "figure_tasks", "figure_cases", "figures_to_draw", "rmse_table", "runs_rows", "render_all"]

QUICK_CASE = (2.0, 1.0)          # (Wo, gamma) of the one simulation in `reproduce --quick`
QUICK_FIGURE = 11                # drawn for QUICK_CASE alone: theory curve and simulation symbols


@dataclass(frozen=True)
class Task:
    """One independent computation of a reproduction: a time-domain run of (Wo, gamma) or a
    grid of frequency-domain cases (RunCache.grid's arguments)."""
    kind: str                    # "simulation" | "grid"
    label: str
    args: tuple = ()
    grid: dict = field(default_factory=dict)


def plan_tasks(quick: bool) -> list:
    """Every independent computation `reproduce` needs, in a fixed order that does not depend on
    what is cached (so task I is the same computation for every process of a job array): the
    time-domain runs (distinct (Wo, gamma) in the figures' order), then the grids."""
    numbers, cases = figures_to_draw(quick)
    tasks = [Task("simulation", f"simulation Wo={w:g} gamma={g:g}", (float(w), float(g)))
             for w, g in dict.fromkeys(tuple(c) for c in cases)]
    if not quick:
        seen = []
        for n in numbers:
            for grid in figures.grids(n):
                if grid not in seen:
                    seen.append(grid)
                    tasks.append(_grid_task(n, grid))
    return tasks


def figure_tasks(n: int) -> list:
    """The tasks of figure n alone (its time-domain runs, then its grids), as plan_tasks makes them."""
    tasks = [Task("simulation", f"simulation Wo={w:g} gamma={g:g}", (float(w), float(g)))
             for w, g in dict.fromkeys(tuple(c) for c in figure_cases(n))]
    return tasks + [_grid_task(n, grid) for grid in figures.grids(n)]


def _grid_task(n: int, grid: dict) -> Task:
    size = len(grid["Wos"]) * len(grid["gammas"])
    extra = "" if grid.get("backflow", True) else ", no backflow term"
    beta = f", beta {grid['beta']:g}" if "beta" in grid else ""
    return Task("grid", f"{grid.get('method', 'perturbation')} grid of figure {n} ({size} cases{beta}"
                        f"{extra})", grid=grid)


def figure_cases(n: int) -> list:
    """The (Wo, gamma) time-domain runs figure n needs (none for a theory-only figure)."""
    mod = figures.module(n)
    return list(mod.simulation_cases(figures.load_spec(n))) if mod.NEEDS_SIMULATION else []


def figures_to_draw(quick: bool) -> tuple:
    """(figure numbers, simulations they need) of `reproduce` (--quick: the theory figures and
    Fig. 3 with the one QUICK_CASE run)."""
    todo = sorted(figures.FIGURES)
    if quick:
        return ([n for n in todo if not figures.module(n).NEEDS_SIMULATION or n in (3, QUICK_FIGURE)],
                [QUICK_CASE])
    return todo, [c for n in todo for c in figure_cases(n)]


def rmse_table(rows: list) -> str:
    """The markdown table of alefsi.data.compare.claim_rows rows, with the notes on the paper's
    claims and the sources of our bounds once below it."""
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


def runs_rows(runs, quick: bool) -> tuple:
    """(claim rows, run summaries) of the simulations the reproduction used."""
    if quick:
        dirs = [Path(runs.get(*QUICK_CASE)["run_dir"])]
    else:
        dirs = list(dict.fromkeys(runs.computed + runs.reused))
    summaries = [(d, load_run(d)) for d in dirs]
    rows = [r for d, s in summaries
            for r in claim_rows(_label(d, runs.preset), s.get("rmse", {}), runs.preset)]
    return rows, summaries


def render_all(numbers, out, runs, theory=None, solid=None, log=print, quick: bool = False) -> tuple:
    """Render the figures: (files, [(n, files, seconds)]); runs None: theory only (solid: the law
    their CSV files name); quick: the simulation figures theory-only, but QUICK_FIGURE for the one
    QUICK_CASE run, so that theory and simulation are seen agreeing."""
    made, timings = [], []
    for n in numbers:
        t = time.perf_counter()
        if quick:
            kw = {"runs": runs, "only": QUICK_CASE} if n == QUICK_FIGURE else {"runs": None}
        else:
            kw = {"runs": runs}
        files = figures.render(n, out, theory=theory, solid=solid, **kw)
        made += files
        timings.append((n, files, time.perf_counter() - t))
        log(f"figure {n}: {', '.join(p.name for p in files)} ({timings[-1][2]:.1f} s)")
    return made, timings
