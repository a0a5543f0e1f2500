"""Fig. 7: axial velocity V_Z in the (Z, Y) plane at T = 0."""
from .contours import render_contours

NEEDS_SIMULATION = True


def simulation_cases(spec):
    return [tuple(c) for c in spec["simulation"]["cases"]]


def render(spec, runs, out_dir):
    return render_contours(spec, runs, out_dir, ["VZ"], "fig07")
