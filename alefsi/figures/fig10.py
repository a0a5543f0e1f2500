"""Fig. 10: displacement components U_Y (top row) and U_Z (bottom row) in the solid at T = 0."""
from .contours import render_contours
from .simdata import cases_from_spec

NEEDS_SIMULATION = True


simulation_cases = cases_from_spec


def render(spec, runs, out_dir):
    return render_contours(spec, runs, out_dir, ["UY", "UZ"], "fig10", solid_only=True)
