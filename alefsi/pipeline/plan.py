"""What `figure N` / `reproduce` will compute, and how long it should take.

    estimate_seconds(preset, numerics)  a documented per-step cost of a preset x its steps
    describe_plan(...)                  the simulations to compute and the cached ones, with the estimate

The per-step costs are the measurements documented in docs/simulation.md (2-core development
machine, warm form cache); they are estimates for planning, not claims about another machine.
"""
from __future__ import annotations

from alefsi.config.methods import METHODS
from alefsi.output.progress import fmt_duration

__all__ = ["SECONDS_PER_STEP", "SETUP_SECONDS", "FIRST_COMPILE_SECONDS", "GRID_SECONDS",
           "estimate_seconds", "describe_plan"]

# the time domain's cost per step by preset, and each frequency-domain method's cost per case of a
# grid: the method registry's (alefsi.config.methods: `cost`, with where each was measured)
SECONDS_PER_STEP = METHODS["time"].cost[1]
SETUP_SECONDS = 2.0         # mesh, forms (warm cache), probe, sampling operators of a ~1e4-cell case
FIRST_COMPILE_SECONDS = 15.0
GRID_SECONDS = {name: m.cost[1] for name, m in METHODS.items() if m.cost[0] == "case"}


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
    `grid_cases` {method: count} of the frequency-domain grids (cached; `jobs` processes share a
    grid's gamma values, which the estimate, an upper bound, does not count on)."""
    lines = []
    procs = f"; {jobs} processes" if jobs > 1 else ""
    grid = [f"{what}: {n} {GRID_SECONDS[m][1]}, about {GRID_SECONDS[m][0]:g} s each when not "
            f"cached: {fmt_duration(n * GRID_SECONDS[m][0])} at most{procs}"
            for m, n in (grid_cases or {}).items() if n]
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
