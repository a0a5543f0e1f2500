"""The map of a sweep (alefsi sweep): RMS(theory - FEM) of <P1> and of the first harmonic P0 over
(Wo, gamma), the paper's 12 simulated cases marked.  Drawing only: the rows come from the sweep."""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm

from .style import subplots

__all__ = ["plot_map", "PAPER_CASES"]

PAPER_CASES = [(w, g) for g in (0.5, 0.75, 1.0, 1.5) for w in (1.0, 2.0, 3.0)]


def plot_map(rows, stem) -> list:
    """RMS(theory - FEM) of <P1> and of P0 over (Wo, gamma); the paper's 12 cases marked."""
    Wo = np.array([r["Wo"] for r in rows])
    g = np.array([r["gamma"] for r in rows])
    fig, ax = subplots(1, 2, width=3.4, height=2.8)
    uW, uG = np.unique(Wo), np.unique(g)
    grid = len(rows) == uW.size * uG.size and uW.size > 1 and uG.size > 1
    for a, key, title in ((ax[0, 0], "rmse_P1", r"RMS$(\langle P_1\rangle_{\rm theory} - \langle P\rangle/\beta_{\rm FEM})$"),
                          (ax[0, 1], "rmse_P0", r"RMS$|P_{0,a} - P_{0,\rm FEM}|$")):
        v = np.array([r[key] for r in rows], dtype=float)           # NaN: a case that failed
        ok = v[np.isfinite(v)]
        lo, hi = (ok.min(), ok.max()) if ok.size else (1e-4, 1e-3)
        norm = LogNorm(vmin=max(lo, 1e-4), vmax=max(hi, 1e-3))
        if grid:                               # a full Wo x gamma grid: cells
            V = np.full((uG.size, uW.size), np.nan)
            V[np.searchsorted(uG, g), np.searchsorted(uW, Wo)] = v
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
    paths = []
    for ext in ("png", "pdf"):
        paths.append(Path(f"{stem}.{ext}"))
        fig.savefig(paths[-1])
    plt.close(fig)
    return paths
