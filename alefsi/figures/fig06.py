"""Fig. 6: pressure field P in the (Z, Y) plane at T = 0 (pressure set to 0 in the solid)."""
from .contours import render_contours

NEEDS_SIMULATION = True


def simulation_cases(spec):
    return [tuple(c) for c in spec["simulation"]["cases"]]


def render(spec, runs, out_dir):
    return render_contours(spec, runs, out_dir, ["P"], "fig06")
