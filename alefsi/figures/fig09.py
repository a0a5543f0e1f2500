"""Fig. 9: interface U_Y and U_Z at T = 0: theory (curves), simulation (symbols)."""
from __future__ import annotations

import numpy as np

from .simdata import cases_from_spec, every, phase_index, theory_for
from .style import COLORS, SeriesLog, save, subplots

NEEDS_SIMULATION = True


simulation_cases = cases_from_spec


def render(spec: dict, runs, out_dir) -> list:
    cases = simulation_cases(spec)
    fig, ax = subplots(1, len(cases), width=2.9)
    log = SeriesLog()
    for j, (Wo, g) in enumerate(cases):
        a = ax[0, j]
        run = runs.get(Wo, g)
        Z = np.asarray(run["Z"])
        th = theory_for(Wo, g, Z)
        i0 = phase_index(run, 0.0)
        s = every(Z)
        for c, key, lab in ((COLORS[0], "UY", "U_Y"), (COLORS[1], "UZ", "U_Z")):
            curve = np.real(th[f"{key}0a"])
            sim = np.asarray(run[f"series_{key}"])[i0]
            a.plot(Z, curve, color=c, label=f"${lab}$ theory")
            a.plot(Z[::s], sim[::s], "o", mfc="none", color=c, ms=3, label=f"${lab}$ simulation")
            log.add(f"({j})", f"{key} theory T=0 Wo={Wo:g} gamma={g:g}", Z, curve)
            log.add(f"({j})", f"{key} simulation T=0 Wo={Wo:g} gamma={g:g}", Z, sim, "simulation")
        a.axhline(0, color="k", lw=0.4)
        a.set_xlabel(r"$Z$")
        a.set_ylabel(r"$U_Y,\ U_Z$ at $T=0$")
        a.set_title(f"({'abc'[j]}) $\\gamma={g:g}$, $\\mathrm{{Wo}}={Wo:g}$")
    ax[0, 0].legend(fontsize=6.5)
    return save(fig, out_dir, "fig09", log)
