"""The map of a sweep (alefsi sweep): RMS(theory - FEM) of <P1> and of the first harmonic P0 over
(Wo, gamma), the paper's 12 simulated cases marked.  Drawing only: the rows come from the sweep."""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm

from .style import savefig_atomic, subplots

__all__ = ["plot_map", "PAPER_CASES"]

PAPER_CASES = [(w, g) for g in (0.5, 0.75, 1.0, 1.5) for w in (1.0, 2.0, 3.0)]


def _cells(Wo, g, Wos, gammas):
    """(sorted Wo values, sorted gamma values, row index -> (i_gamma, i_Wo)) of the grid's cells,
    or None when the rows are not a full grid of at least 2 x 2.  Wos, gammas: the sweep's plan
    (the grid is the plan's, never guessed from the rows' printed digits); without them the
    distinct values of the rows, to 10 significant digits."""
    if Wos is None or gammas is None:
        Wos, gammas = (np.unique(np.array([float(f"{x:.10g}") for x in v])) for v in (Wo, g))
    uW, uG = np.unique(np.asarray(Wos, float)), np.unique(np.asarray(gammas, float))
    if len(Wo) != uW.size * uG.size or uW.size < 2 or uG.size < 2:
        return None
    at = []
    for w, x in zip(Wo, g):
        i, j = int(np.argmin(np.abs(uG - x))), int(np.argmin(np.abs(uW - w)))
        if not (np.isclose(uG[i], x, rtol=1e-9, atol=0) and np.isclose(uW[j], w, rtol=1e-9, atol=0)):
            return None
        at.append((i, j))
    return (uW, uG, at) if len(set(at)) == len(at) else None


def plot_map(rows, stem, Wos=None, gammas=None) -> list:
    """RMS(theory - FEM) of <P1> and of P0 over (Wo, gamma); the paper's 12 cases marked.  A full
    Wo x gamma grid (the plan's Wos x gammas when given) is drawn as cells, anything else as
    squares at the cases."""
    Wo = np.array([r["Wo"] for r in rows])
    g = np.array([r["gamma"] for r in rows])
    fig, ax = subplots(1, 2, width=3.4, height=2.8)
    cells = _cells(Wo, g, Wos, gammas)
    grid = cells is not None
    for a, key, title in ((ax[0, 0], "rmse_P1", r"RMS$(\langle P_1\rangle_{\rm theory} - \langle P\rangle/\beta_{\rm FEM})$"),
                          (ax[0, 1], "rmse_P0", r"RMS$|P_{0,a} - P_{0,\rm FEM}|$")):
        v = np.array([r[key] for r in rows], dtype=float)           # NaN: a case that failed
        ok = v[np.isfinite(v)]
        lo, hi = (ok.min(), ok.max()) if ok.size else (1e-4, 1e-3)
        norm = LogNorm(vmin=max(lo, 1e-4), vmax=max(hi, 1e-3))
        if grid:                               # a full Wo x gamma grid: cells
            uW, uG, at = cells
            V = np.full((uG.size, uW.size), np.nan)
            for (i, j), x in zip(at, v):
                V[i, j] = x
            sc = a.pcolormesh(uW, uG, V, shading="nearest", cmap="viridis", norm=norm)
            if uG.min() > 0 and uG.max() / uG.min() > 3:       # gamma ~ doubling: a log axis
                a.set_yscale("log")
                a.set_yticks(uG)
                a.set_yticklabels([f"{x:g}" for x in uG])
                a.minorticks_off()
        else:
            sc = a.scatter(Wo, g, c=v, s=40, marker="s", cmap="viridis", norm=norm)
        cb = fig.colorbar(sc, ax=a)
        cb.set_label("RMSE", fontsize=8)
        pw, pg = zip(*PAPER_CASES)
        a.plot(pw, pg, "o", mfc="none", mec="r", ms=7, label="paper's simulated cases")
        a.set_xlabel(r"$\mathrm{Wo}$")
        a.set_ylabel(r"$\gamma$")
        a.set_title(title, fontsize=8)
    ax[0, 0].legend(loc="upper center", bbox_to_anchor=(0.5, -0.22), fontsize=7)
    try:
        return [savefig_atomic(fig, Path(f"{stem}.{ext}")) for ext in ("png", "pdf")]
    finally:
        plt.close(fig)
