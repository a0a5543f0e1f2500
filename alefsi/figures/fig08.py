"""Fig. 8: interface U_Y(Z,T) over one cycle: theory Re[UY0a e^{iT}] (curves), simulation (symbols)."""
from __future__ import annotations

from .fig05 import render_phases, simulation_cases  # noqa: F401  (same layout as Fig. 5)

NEEDS_SIMULATION = True


def render(spec: dict, runs, out_dir) -> list:
    return render_phases(spec, runs, out_dir, "UY", "UY0a", r"$U_Y(Z,T)$", "fig08")
