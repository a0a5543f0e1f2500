"""Fig. 9: interface U_Y and U_Z at T = 0: theory (curves), simulation (symbols)."""
from __future__ import annotations

import numpy as np

from .simdata import case_panels, cases_from_spec, every, phase_index
from .style import COLORS, legend_outside, save

NEEDS_SIMULATION = True


simulation_cases = cases_from_spec


def render(spec: dict, runs, out_dir) -> list:
    fig, log, panels = case_panels(spec, runs)
    for a, j, Wo, g, run, Z, th in panels:
        i0 = phase_index(run, 0.0)
        s = every(Z)
        for c, key, lab in ((COLORS[0], "UY", "U_Y"), (COLORS[1], "UZ", "U_Z")):
            curve = np.real(th[f"{key}0a"])
            sim = np.asarray(run[f"series_{key}"])[i0]
            a.plot(Z, curve, color=c, label=f"${lab}$ theory")
            a.plot(Z[::s], sim[::s], "o", mfc="none", color=c, ms=3, label=f"${lab}$ simulation")
            log.add(f"({j})", f"{key} theory T=0 Wo={Wo:g} gamma={g:g}", Z, curve)
            log.add(f"({j})", f"{key} simulation T=0 Wo={Wo:g} gamma={g:g}", Z, sim, "simulation")
        a.axhline(0, color="0.6", lw=0.4)              # a guide at 0
        a.set_xlabel(r"$Z$")
        a.set_ylabel(r"$U_Y,\ U_Z$ at $T=0$")
        a.set_title(f"({'abc'[j]}) $\\gamma={g:g}$, $\\mathrm{{Wo}}={Wo:g}$")
    legend_outside(panels[-1][0], fontsize=6.5)
    return save(fig, out_dir, "fig09", log)
