"""Fig. 3: (a) <P1>(Z) at fixed gamma for several Wo (+ time-domain simulation symbols as in the
paper, and squares from the perturbation FEM at every profile Wo it was run for); (b) <Q1>(Wo) for
four gamma (+ the rectified flux of the perturbation FEM, issue 12).  Both FEM sets at the caption's
theta and vartheta: eps fixed at the paper's value for gamma = 0.75, which is what fixes theta and
vartheta."""
from __future__ import annotations

import numpy as np

import theory
from theory.params import paper_eps

from .simdata import variant
from .style import COLORS, SeriesLog, legend_outside, save, subplots

NEEDS_SIMULATION = True      # symbols on panel (a); the theory curves need none


def simulation_cases(spec: dict) -> list:
    return [tuple(c) for c in spec.get("simulation", {}).get("cases", [])]


def grids(spec: dict) -> list:
    """The perturbation-FEM grids the figure asks the run cache for (RunCache.grid's
    arguments): the flux panel's Wo x gamma at the caption's eps, with the profiles."""
    p = spec.get("perturbation")
    if not p:
        return []
    t = spec["theory"]
    return [{"Wos": list(p["Wos"]), "gammas": [float(g) for g in t["flux_gammas"]],
             "eps": float(paper_eps(t["profile_gamma"])), "profiles": True}]


def render(spec: dict, runs, out_dir) -> list:
    t = spec["theory"]
    th, vth = t["theta"], t["vartheta"]
    fig, ax = subplots(1, 2, width=3.4)
    a, b = ax[0, 0], ax[0, 1]
    log = SeriesLog()
    g = t["profile_gamma"]
    G = np.asarray(t["flux_gammas"], dtype=float)
    rows = []
    if runs is not None:
        for grid in grids(spec):
            rows += runs.grid(**grid)
    for c, W in zip(COLORS, t["profile_Wo"]):
        r = theory.streaming(W, g, th, vth, nz=201, variant=variant(spec))
        a.plot(r.Z, r.P1, color=c, label=rf"$\mathrm{{Wo}}={W:g}$")
        log.add("a", f"<P1> Wo={W:g}", r.Z, r.P1)
        run = runs.get(W, g) if runs is not None and (W, g) in simulation_cases(spec) else None
        if run is not None:
            Zs, Ps = np.asarray(run["Z"]), np.asarray(run["P1_sim"])
            step = max(1, Zs.size // 20)
            a.plot(Zs[::step], Ps[::step], "o", mfc="none", color=c, ms=3.5)
            log.add("a", f"<P>/beta simulation Wo={W:g}", Zs, Ps, "simulation")
        prof = [x for x in rows if abs(x["gamma"] - g) < 1e-9 and abs(x["Wo"] - W) < 1e-9]
        if prof:                 # between the time-domain symbols, so both stay visible
            Zs, Ps = prof[0]["Z_profile"], prof[0]["P1_profile"]
            step = max(2, Zs.size // 20)
            a.plot(Zs[step // 2::step], Ps[step // 2::step], "s", mfc="none", color=c, ms=3)
            log.add("a", f"<P>/beta perturbation FEM Wo={W:g}", Zs, Ps, "simulation")
    a.set_xlabel(r"$Z$")
    a.set_ylabel(r"$\langle P_1\rangle$")
    a.set_title(rf"(a) $\gamma={g:g}$")
    if runs is not None:
        a.plot([], [], "o", mfc="none", color="0.3", ms=3.5, label="simulation")
    if rows:
        a.plot([], [], "s", mfc="none", color="0.3", ms=3, label="perturbation FEM")
    legend_outside(a)
    Wo = np.linspace(t["Wo_min"], t["Wo_max"], t["n_Wo"])
    W2, G2 = np.meshgrid(Wo, G, indexing="ij")
    Q = theory.streaming(W2, G2, th, vth, Z=[0.0, 1.0], variant=variant(spec)).Q1
    for j, (c, gg) in enumerate(zip(COLORS, G)):
        b.plot(Wo, Q[:, j], color=c, label=rf"$\gamma={gg:g}$")
        log.add("b", f"<Q1> gamma={gg:g}", Wo, Q[:, j])
    if rows:
        for c, gg in zip(COLORS, G):
            r = [x for x in rows if abs(x["gamma"] - gg) < 1e-9]
            Wp, Qp = [x["Wo"] for x in r], [x["Q1_sim"] for x in r]
            b.plot(Wp, Qp, "s", mfc="none", color=c, ms=3.5)
            log.add("b", f"<Q>/beta perturbation FEM gamma={gg:g}", Wp, Qp, "simulation")
        b.plot([], [], "s", mfc="none", color="0.3", ms=3.5, label="perturbation FEM")
    b.axhline(1 / 16, color="k", lw=0.8, ls=":", label=r"$1/16$ ($\mathrm{Wo}, \gamma \to 0$)")
    b.set_xlabel(r"$\mathrm{Wo}$")
    b.set_ylabel(r"$\langle Q_1\rangle$")
    b.set_title(rf"(b) $\theta={th:g}$, $\vartheta={vth:g}$")
    legend_outside(b)
    return save(fig, out_dir, "fig03", log)
