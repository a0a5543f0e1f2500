"""Fig. 13 (Appendix C): Re UY0a and Re P0a with weak tension (clamped interface), theory only."""
from __future__ import annotations

import numpy as np

from theory import primary
from theory.params import paper_foundation

from .simdata import variant
from .style import COLORS, SeriesLog, legend_outside, save, subplots

NEEDS_SIMULATION = False


def render(spec: dict, runs, out_dir) -> list:
    t = spec["theory"]
    g, W = t["gamma"], t["Wo"]
    th, vth = (float(x) for x in paper_foundation(g))
    Z = np.linspace(0, 1, t["nz"])
    fig, ax = subplots(1, 2, width=3.3)
    log = SeriesLog()
    plain = primary(W, g, th, vth, Z=Z, variant=variant(spec))
    ax[0, 0].plot(Z, plain.UY0a.real, "k--", lw=0.9, label="no tension")
    ax[0, 1].plot(Z, plain.P0a.real, "k--", lw=0.9, label="no tension")
    log.add("a", "Re UY0a no tension", Z, plain.UY0a.real)
    log.add("b", "Re P0a no tension", Z, plain.P0a.real)
    for c, T in zip(COLORS, t["tensions"]):
        r = primary(W, g, th, vth, Z=Z, tension=T, variant=variant(spec))
        lab = rf"$\mathcal{{T}}={T:g}$"
        ax[0, 0].plot(Z, r.UY0a.real, color=c, label=lab)
        ax[0, 1].plot(Z, r.P0a.real, color=c, label=lab)
        log.add("a", f"Re UY0a T={T:g}", Z, r.UY0a.real)
        log.add("b", f"Re P0a T={T:g}", Z, r.P0a.real)
    ax[0, 0].set_ylabel(r"$\mathrm{Re}[U_{Y,0,a}]$")
    ax[0, 1].set_ylabel(r"$\mathrm{Re}[P_{0,a}]$")
    for a_, lab in zip(ax[0], "ab"):
        a_.set_xlabel(r"$Z$")
        a_.set_title(rf"({lab}) $\gamma={g:g}$, $\mathrm{{Wo}}={W:g}$")
    legend_outside(ax[0, -1])                   # the same entries in both panels
    return save(fig, out_dir, "fig13", log)
