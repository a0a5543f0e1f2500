"""Fig. 2: kappa(Wo) for select gamma with its large-Wo asymptotics and Wo_c; Re P0a(Z) shapes (theory only)."""
from __future__ import annotations

import numpy as np

from theory import asymptotics, kappa, primary

from .simdata import variant
from .style import COLORS, SeriesLog, legend_outside, save, subplots

NEEDS_SIMULATION = False


def render(spec: dict, runs, out_dir) -> list:
    t = spec["theory"]
    th, vth = t["theta"], t["vartheta"]
    v = variant(spec)
    vth_k = 0.0 if v == "published-script" else vth     # the variant's kappa: no vartheta term
    Wo = np.geomspace(t["Wo_min"], t["Wo_max"], t["n_Wo"])
    fig, ax = subplots(1, 2, width=3.4)
    a, b = ax[0, 0], ax[0, 1]
    log = SeriesLog()
    for c, g in zip(COLORS, t["gammas"]):
        k = kappa(Wo, g, th, vth, variant=v)
        a.plot(Wo, k.real, "-", color=c, label=rf"$\gamma={g:g}$")
        a.plot(Wo, k.imag, ":", color=c)
        big = Wo > 3 * asymptotics.Wo_c(g, th, vth_k) / 4
        ka = asymptotics.kappa_large_Wo(Wo[big], g, th, vth_k)
        a.plot(Wo[big], ka.real, "--", color=c, lw=0.9)
        a.plot(Wo[big], ka.imag, "--", color=c, lw=0.9)
        a.axvline(float(asymptotics.Wo_c(g, th, vth_k)), color=c, lw=0.6,
                  label=rf"$\mathrm{{Wo}}_c$, $\gamma={g:g}$")
        log.add("a", f"Re kappa gamma={g:g}", Wo, k.real)
        log.add("a", f"Im kappa gamma={g:g}", Wo, k.imag)
        log.add("a", f"Re kappa large-Wo gamma={g:g}", Wo[big], ka.real, "asymptotic")
        log.add("a", f"Im kappa large-Wo gamma={g:g}", Wo[big], ka.imag, "asymptotic")
    a.axhline(1 / np.sqrt(th), color="k", ls="-.", lw=1.6, label=r"$1/\sqrt{\theta}$")
    # line styles (proxies with no data): what solid, dotted and dashed mean
    a.plot([], [], "-", color="0.3", label=r"$\mathrm{Re}[\kappa]$")
    a.plot([], [], ":", color="0.3", label=r"$\mathrm{Im}[\kappa]$")
    a.plot([], [], "--", color="0.3", lw=0.9, label=r"large-$\mathrm{Wo}$ asymptotics")
    a.set_xscale("log")
    a.set_xlabel(r"$\mathrm{Wo}$")
    a.set_ylabel(r"$\mathrm{Re}[\kappa]$ (solid), $\mathrm{Im}[\kappa]$ (dotted)")
    a.set_title(rf"(a) $\theta={th:g}$, $\vartheta={vth:g}$")
    legend_outside(a)
    Z = np.linspace(0, 1, 401)
    for c, W in zip(COLORS, t["shape_Wo"]):
        P = primary(W, t["shape_gamma"], th, vth, Z=Z, variant=v).P0a.real
        b.plot(Z, P, color=c, label=rf"$\mathrm{{Wo}}={W:g}$")
        log.add("b", f"Re P0a Wo={W:g}", Z, P)
    b.axhline(0, color="0.6", lw=0.5)              # a guide at 0, not a reference value
    b.set_xlabel(r"$Z$")
    b.set_ylabel(r"$\mathrm{Re}[P_{0,a}(Z)]$")
    b.set_title(rf"(b) $\gamma={t['shape_gamma']:g}$")
    legend_outside(b)
    return save(fig, out_dir, "fig02", log)
