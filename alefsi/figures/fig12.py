"""Fig. 12: streaming displacements <U_Y>/beta, <U_Z>/beta at one gamma for several Wo."""
from __future__ import annotations

import numpy as np

from .simdata import every, theory_for, variant
from .style import COLORS, SeriesLog, legend_outside, save, subplots

NEEDS_SIMULATION = True


def simulation_cases(spec: dict) -> list:
    s = spec["simulation"]
    return [(W, s["gamma"]) for W in s["Wos"]]


def render(spec: dict, runs, out_dir) -> list:
    s = spec["simulation"]
    g = s["gamma"]
    fig, ax = subplots(1, 2, width=3.3)
    log = SeriesLog()
    for c, W in zip(COLORS, s["Wos"]):
        run = runs.get(W, g)
        Z = np.asarray(run["Z"])
        th = theory_for(W, g, Z, variant(spec))
        st = every(Z)
        for a, key, sim_key in ((ax[0, 0], "UY1", "UY1_sim"), (ax[0, 1], "UZ1", "UZ1_sim")):
            a.plot(Z, th[key], color=c, label=rf"$\mathrm{{Wo}}={W:g}$")
            a.plot(Z[::st], np.asarray(run[sim_key])[::st], "o", mfc="none", color=c, ms=3)
            log.add(key, f"{key} theory Wo={W:g} gamma={g:g}", Z, th[key])
            log.add(key, f"{key} simulation Wo={W:g} gamma={g:g}", Z, run[sim_key], "simulation")
    ax[0, 0].set_ylabel(r"$\langle U_Y\rangle/\beta$")
    ax[0, 1].set_ylabel(r"$\langle U_Z\rangle/\beta$")
    for a, lab in zip(ax[0], "ab"):
        a.set_xlabel(r"$Z$")
        a.axhline(0, color="0.6", lw=0.4)              # a guide at 0
        a.set_title(f"({lab}) $\\gamma={g:g}$")
    ax[0, -1].plot([], [], "o", mfc="none", color="0.3", ms=3, label="simulation")
    legend_outside(ax[0, -1], fontsize=6.5)
    return save(fig, out_dir, "fig12", log)
