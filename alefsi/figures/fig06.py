"""Fig. 6: pressure field P in the (Z, Y) plane at T = 0, drawn on the fluid only (the paper sets the
pressure in the solid to 0; we do not draw that region)."""
from .contours import render_contours
from .simdata import cases_from_spec

NEEDS_SIMULATION = True


simulation_cases = cases_from_spec


def render(spec, runs, out_dir):
    return render_contours(spec, runs, out_dir, ["P"], "fig06")
