"""Fig. 15 (not in the paper; issue 19): the amplitude axis of the model-validity map.  The O(beta)
theory against the finite-amplitude periodic state (harmonic balance, no time error) at the paper's
12 (Wo, gamma) and several beta: (a) max <P>/beta and (b) <Q>/beta (theory: flat lines, the FEM:
symbols), (c) the RMSE of the theory's <P1> and (d) of its primary harmonic P0 against the FEM.
Beside the figure, fig15_table.md: per case, the beta at which the <P1> error is twice its
small-beta value and the inlet pressure that is in the paper's device (alefsi.data.amplitude)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from alefsi.data.amplitude import amplitude_table, markdown
from alefsi.output.rundir import write_bytes_atomic

from .style import COLORS, SeriesLog, legend_outside, save, subplots

NEEDS_SIMULATION = True
MARKERS = ("o", "s", "^", "D", "v")


def simulation_cases(spec: dict) -> list:
    return []                       # no time-domain runs: harmonic-balance grids, one per beta


def grids(spec: dict) -> list:
    """One harmonic-balance grid of the 12 cases per beta (with the spec's Numerics fields,
    [amplitude.numerics]: one mesh for every beta)."""
    a = spec["amplitude"]
    over = dict(a.get("numerics", {}))
    return [{"Wos": list(a["Wos"]), "gammas": list(a["gammas"]), "method": "harmonic-balance",
             "beta": float(b), **over} for b in a["betas"]]


def _series(rows, Wo, g, key):
    rs = sorted((r for r in rows if r["Wo"] == Wo and r["gamma"] == g), key=lambda r: r["beta"])
    return np.array([r["beta"] for r in rs]), np.array([r[key] for r in rs], dtype=float)


def _deflection_axis(axes, rows) -> None:
    """A second axis on top of the upper panels: at each beta of the grid, the largest deflection
    of the wall over the 12 cases (max |u_y| over Z and the cycle) in units of h0."""
    by = {}
    for r in rows:
        d = float(r.get("max_deflection_h0", float("nan")))
        if np.isfinite(d):
            by[float(r["beta"])] = max(by.get(float(r["beta"]), 0.0), d)
    if not by:
        return
    b = sorted(by)
    keep = [x for i, x in enumerate(b) if i == 0 or x / b[i - 1] > 2.5 or x == b[-1]]  # legible
    for axis in axes:
        top = axis.secondary_xaxis("top")
        top.set_xticks(keep)
        top.set_xticks([], minor=True)
        top.set_xticklabels([f"{by[x]:.2g}" for x in keep], fontsize=6)
        top.set_xlabel(r"max wall deflection / $h_0$", fontsize=6, labelpad=1)
        axis.set_title(axis.get_title(), fontsize=8, pad=9)       # clear of the second axis


def render(spec: dict, runs, out_dir) -> list:
    fig, ax = subplots(2, 2, width=3.1, height=2.5)
    log = SeriesLog()
    if runs is None:
        return save(fig, out_dir, "fig15", log)
    rows = [r for g in grids(spec) for r in runs.grid(**g)]
    a = spec["amplitude"]
    Wos, gammas = [float(w) for w in a["Wos"]], [float(g) for g in a["gammas"]]
    panels = ((ax[0, 0], "a", "max_P1_sim", "max_P1_theory", r"(a) $\max_Z \langle P\rangle/\beta$"),
              (ax[0, 1], "b", "Q1_sim", "Q1_theory", r"(b) $\langle Q\rangle/\beta$"),
              (ax[1, 0], "c", "rmse_P1", None, r"(c) RMSE of $\langle P_1\rangle$ (theory - FEM)"),
              (ax[1, 1], "d", "rmse_P0", None, r"(d) RMSE of $P_0$ (theory - FEM)"))
    for axis, name, key, th_key, title in panels:
        for i, g in enumerate(gammas):
            for j, Wo in enumerate(Wos):
                b, y = _series(rows, Wo, g, key)
                label = f"Wo={Wo:g} gamma={g:g}"
                c, m = COLORS[i % len(COLORS)], MARKERS[j % len(MARKERS)]
                axis.plot(b, y, m, color=c, mfc="none", ms=4,
                          label=label if name == "a" else None)
                log.add(name, f"{key} {label}", b, y, "simulation")
                if th_key is None:
                    axis.plot(b, y, "-", color=c, lw=0.6)
                else:
                    _, t = _series(rows, Wo, g, th_key)
                    axis.plot(b, t, "-", color=c, lw=0.8)
                    log.add(name, f"{th_key} {label}", b, t, "theory")
        axis.set_xscale("log")
        if th_key is None:
            axis.set_yscale("log")
        axis.set_xlabel(r"$\beta$")
        axis.set_title(title, fontsize=8)
    _deflection_axis(ax[0], rows)
    legend_outside(ax[0, 1], handles=ax[0, 0].get_legend_handles_labels()[0], fontsize=6)
    fig.suptitle("lines: O(beta) theory (a, b); symbols: harmonic-balance FEM at finite beta",
                 fontsize=8)
    files = save(fig, out_dir, "fig15", log)
    table = Path(out_dir) / "fig15_table.md"
    text = ("# Fig. 15: the theory's <P1> error against the harmonic-balance FEM vs beta\n\n"
            + markdown(amplitude_table(rows, "rmse_P1"), "rmse_P1") + "\n\n"
            + "## Its primary harmonic P0\n\n" + markdown(amplitude_table(rows, "rmse_P0"), "rmse_P0")
            + "\n")
    write_bytes_atomic(table, text.encode())
    return files + [table]
