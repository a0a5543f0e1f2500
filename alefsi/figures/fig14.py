"""Fig. 14 (not in the paper; issue 12): the model-validity map.  RMSE between the lubrication
theory and the perturbation FEM (exact to the theory's order, no time error) of the streaming
pressure <P1> and of the primary harmonic P0 over (Wo, gamma), the paper's geometry at each gamma,
with and without the outlet backflow term (its mean outlet pressure ~ rho <v^2> is not in the
theory); the paper's 12 simulated cases marked."""
from __future__ import annotations

import numpy as np
from matplotlib.colors import LogNorm

from .style import SeriesLog, save, subplots
from .sweep_map import PAPER_CASES

NEEDS_SIMULATION = True


def simulation_cases(spec: dict) -> list:
    return []                       # no time-domain runs: the perturbation grid is computed in render


def grids(spec: dict) -> list:
    """The perturbation-FEM grids the figure asks the run cache for: the map with and without the
    outlet backflow term."""
    m = spec["map"]
    return [{"Wos": list(m["Wos"]), "gammas": list(m["gammas"])},
            {"Wos": list(m["Wos"]), "gammas": list(m["gammas"]), "backflow": False}]


def _panel(a, rows, key, title, log, name, norm):
    Wo, g = np.array([r["Wo"] for r in rows]), np.array([r["gamma"] for r in rows])
    uW, uG = np.unique(Wo), np.unique(g)
    V = np.full((uG.size, uW.size), np.nan)
    V[np.searchsorted(uG, g), np.searchsorted(uW, Wo)] = [r[key] for r in rows]
    sc = a.pcolormesh(uW, uG, V, shading="nearest", cmap="viridis", norm=norm)
    a.set_yscale("log")
    a.set_yticks(uG)
    a.set_yticklabels([f"{x:g}" for x in uG])
    a.minorticks_off()
    pw, pg = zip(*PAPER_CASES)
    a.plot(pw, pg, "o", mfc="none", mec="r", ms=6, label="the paper's simulated cases")
    a.set_xlabel(r"$\mathrm{Wo}$")
    a.set_ylabel(r"$\gamma$")
    a.set_title(title, fontsize=8)
    for gg in uG:
        r = [x for x in rows if x["gamma"] == gg]
        log.add(name, f"{key} gamma={gg:g}", [x["Wo"] for x in r], [x[key] for x in r], "simulation")
    return sc


def render(spec: dict, runs, out_dir) -> list:
    fig, ax = subplots(1, 3, width=3.0, height=2.6)
    log = SeriesLog()
    if runs is None:
        return save(fig, out_dir, "fig14", log)
    with_bf, no_bf = (runs.grid(**g) for g in grids(spec))
    values = [r[k] for rows, k in ((with_bf, "rmse_P1"), (no_bf, "rmse_P1"), (with_bf, "rmse_P0"))
              for r in rows if np.isfinite(r[k])]      # a failed case has none (a blank cell)
    top = max(values, default=6e-3)
    norm = LogNorm(vmin=5e-3, vmax=max(top, 6e-3))   # one scale: the panels compare by colour
    _panel(ax[0, 0], with_bf, "rmse_P1", r"(a) $\langle P_1\rangle$", log, "a", norm)
    _panel(ax[0, 1], no_bf, "rmse_P1", r"(b) $\langle P_1\rangle$, no outlet backflow term", log, "b", norm)
    sc = _panel(ax[0, 2], with_bf, "rmse_P0", r"(c) $P_0$ (first harmonic)", log, "c", norm)
    fig.colorbar(sc, ax=ax[0, :].tolist()).set_label("RMSE (theory - perturbation FEM)", fontsize=8)
    fig.suptitle("circles: the paper's 12 simulated cases", fontsize=8)
    return save(fig, out_dir, "fig14", log)
