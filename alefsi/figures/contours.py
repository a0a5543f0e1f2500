"""Figs. 6, 7, 10: fields in the (Z, Y) plane at T = 0 from the run's end-of-run snapshot.

The snapshot (snapshot_T0.npz, written by the solver at the last step, which is T = 0) holds vertex
coordinates of the reference mesh, the triangles, their subdomain (1 fluid, 2 solid) and vertex values
of p, v_z, u_y, u_z in scaled units (h0 = mu_f = omega = 1).  Scalings: P = p/p0,
V_Z = v_z/v_c with v_c = eps_f h0 p0/mu_f, U = u/(beta h0).
"""
from __future__ import annotations

import matplotlib.tri as mtri
import numpy as np

from .simdata import cases_from_spec
from .style import SeriesLog, save, subplots

FIELDS = {
    "P": (r"$P$", "p"),
    "VZ": (r"$V_Z$", "vz"),
    "UY": (r"$U_Y$", "uy"),
    "UZ": (r"$U_Z$", "uz"),
}


def scaled_field(run: dict, key: str) -> np.ndarray:
    s = run["snapshot"]
    case = run["case"]
    p0 = case["scaled"]["p0"]
    beta = case["dimensionless"]["beta"]
    eps_f = case["dimensionless"]["eps_f"]
    raw = np.asarray(s[FIELDS[key][1]])
    if key == "P":
        return raw / p0
    if key == "VZ":
        return raw / (eps_f * p0)            # v_c = eps_f h0 p0/mu_f with h0 = mu_f = 1
    return raw / beta                        # u/(beta h0), h0 = 1


# the subdomain each field is drawn on (cell_domain: 1 fluid, 2 solid): the pressure lives in the
# fluid only (it is pinned to 0 in the solid), the solid figures show the solid
FLUID, SOLID = 1, 2
DRAWN_ON = {"P": FLUID}


def render_contours(spec, runs, out_dir, rows, name, solid_only=False):
    cases = cases_from_spec(spec)
    fig, ax = subplots(len(rows), len(cases), width=2.9, height=1.7)
    log = SeriesLog()
    for j, (Wo, g) in enumerate(cases):
        run = runs.get(Wo, g)
        s = run["snapshot"]
        l = run["case"]["scaled"]["l"]
        y = np.asarray(s["coordinates"])
        tri = np.asarray(s["triangles"])
        dom = np.asarray(s["cell_domain"])
        for i, key in enumerate(rows):
            a = ax[i, j]
            where = SOLID if solid_only else DRAWN_ON.get(key)
            keep = dom == where if where is not None else np.ones(tri.shape[0], bool)
            T = mtri.Triangulation(y[:, 0] / l, y[:, 1], tri[keep])
            f = scaled_field(run, key)
            used = np.unique(tri[keep])                # the colour range of the drawn region only
            lo, hi = float(np.min(f[used])), float(np.max(f[used]))
            if lo < 0 < hi:                  # diverging map, symmetric about zero
                m = max(-lo, hi)
                cs = a.tricontourf(T, f, levels=np.linspace(-m, m, 25), cmap="RdBu_r")
            else:
                cs = a.tricontourf(T, f, levels=21, cmap="viridis")
            fig.colorbar(cs, ax=a, label=FIELDS[key][0], shrink=0.9)
            a.set_xlabel(r"$Z$")
            a.set_ylabel(r"$Y$")
            if where == SOLID:
                a.set_ylim(1.0, float(np.max(y[:, 1])))
            elif where == FLUID:
                a.set_ylim(0.0, 1.0)
            a.set_title(f"({'abcdef'[i * len(cases) + j]}) $\\gamma={g:g}$, $\\mathrm{{Wo}}={Wo:g}$")
            iface = np.isclose(y[:, 1], 1.0)
            order = np.argsort(y[iface, 0])
            log.add(f"{key}", f"{key} at Y=1, T=0, Wo={Wo:g} gamma={g:g}", y[iface, 0][order] / l,
                    f[iface][order], "simulation")
    return save(fig, out_dir, name, log)
