"""Fig. 7: axial velocity V_Z in the (Z, Y) plane at T = 0."""
from .contours import render_contours
from .simdata import cases_from_spec

NEEDS_SIMULATION = True


simulation_cases = cases_from_spec


def render(spec, runs, out_dir):
    return render_contours(spec, runs, out_dir, ["VZ"], "fig07")
