"""Fig. 11: streaming pressure <P>/beta for 3 gamma x 3 Wo: theory <P1> (curves), simulation (symbols)."""
from __future__ import annotations

import numpy as np

from .simdata import every, theory_for, variant
from .style import COLORS, SeriesLog, legend_outside, save, subplots

NEEDS_SIMULATION = True


def simulation_cases(spec: dict) -> list:
    s = spec["simulation"]
    return [(W, g) for g in s["gammas"] for W in s["Wos"]]


def render(spec: dict, runs, out_dir) -> list:
    s = spec["simulation"]
    fig, ax = subplots(1, len(s["gammas"]), width=2.9)
    log = SeriesLog()
    for j, g in enumerate(s["gammas"]):
        a = ax[0, j]
        for c, W in zip(COLORS, s["Wos"]):
            run = runs.get(W, g)
            Z = np.asarray(run["Z"])
            th = theory_for(W, g, Z, variant(spec))
            st = every(Z)
            a.plot(Z, th["P1"], color=c, label=rf"$\mathrm{{Wo}}={W:g}$")
            a.plot(Z[::st], np.asarray(run["P1_sim"])[::st], "o", mfc="none", color=c, ms=3)
            log.add(f"({j})", f"<P1> theory Wo={W:g} gamma={g:g}", Z, th["P1"])
            log.add(f"({j})", f"<P>/beta simulation Wo={W:g} gamma={g:g}", Z, run["P1_sim"], "simulation")
        a.set_xlabel(r"$Z$")
        a.set_ylabel(r"$\langle P_1\rangle \equiv \langle P\rangle/\beta$")
        a.set_title(f"({'abc'[j]}) $\\gamma={g:g}$")
    ax[0, -1].plot([], [], "o", mfc="none", color="0.3", ms=3, label="simulation")
    legend_outside(ax[0, -1], fontsize=6.5)                 # the same Wo in every panel
    return save(fig, out_dir, "fig11", log)
