"""Fig. 10: displacement components U_Y (top row) and U_Z (bottom row) in the solid at T = 0."""
from .contours import render_contours

NEEDS_SIMULATION = True


def simulation_cases(spec):
    return [tuple(c) for c in spec["simulation"]["cases"]]


def render(spec, runs, out_dir):
    return render_contours(spec, runs, out_dir, ["UY", "UZ"], "fig10", solid_only=True)
