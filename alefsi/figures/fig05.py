"""Fig. 5: P(Z,T) at five phases for three cases: theory Re[P0a e^{iT}] (curves), simulation (symbols)."""
from __future__ import annotations

import numpy as np

from .simdata import PHASE_LABELS, PHASES, case_panels, cases_from_spec, every, phase_index
from .style import COLORS, legend_outside, save

NEEDS_SIMULATION = True



simulation_cases = cases_from_spec


def render_phases(spec, runs, out_dir, series_key, theory_key, ylabel, name) -> list:
    fig, log, panels = case_panels(spec, runs)
    for a, j, Wo, g, run, Z, th in panels:
        s = every(Z)
        for c, T, lab in zip(COLORS, PHASES, PHASE_LABELS):
            curve = np.real(th[theory_key] * np.exp(1j * T))
            sim = np.asarray(run[f"series_{series_key}"])[phase_index(run, T)]
            a.plot(Z, curve, color=c, label=rf"$T={lab}$")
            a.plot(Z[::s], sim[::s], "o", mfc="none", color=c, ms=3)
            log.add(f"({j})", f"theory T={T:.4f} Wo={Wo:g} gamma={g:g}", Z, curve)
            log.add(f"({j})", f"simulation T={T:.4f} Wo={Wo:g} gamma={g:g}", Z, sim, "simulation")
        a.axhline(0, color="0.6", lw=0.4)              # a guide at 0
        a.set_xlabel(r"$Z$")
        a.set_ylabel(ylabel)
        a.set_title(f"({'abc'[j]}) $\\gamma={g:g}$, $\\mathrm{{Wo}}={Wo:g}$")
    last = panels[-1][0]
    last.plot([], [], "-", color="0.3", label="theory (curves)")
    last.plot([], [], "o", mfc="none", color="0.3", ms=3, label="simulation (symbols)")
    legend_outside(last, fontsize=6.5)
    return save(fig, out_dir, name, log)


def render(spec: dict, runs, out_dir) -> list:
    return render_phases(spec, runs, out_dir, "P", "P0a", r"$P(Z,T)$", "fig05")
