"""The amplitude axis of the model-validity map (issue 19): how the O(beta) theory's error against
the finite-amplitude periodic state (harmonic balance) grows with the compliance number beta.

    doubling_beta(betas, errors)   the beta at which an error is twice its small-beta value
    converged_up_to(betas, errors) the largest beta up to which every case converged
    device_pressure(beta)          the inlet pressure amplitude p0 [Pa] that beta is in the paper's device
    amplitude_table(rows)          per (Wo, gamma): small-beta errors, doubling beta, its p0
    markdown(table)                that table as markdown

`rows` are sweep rows (alefsi.pipeline.sweep: Wo, gamma, beta, rmse_P1, rmse_P0, ...) of one method
over several beta.  No dolfin.
"""
from __future__ import annotations

import math

import numpy as np

from alefsi.config.validate import CORNER_SPAN
from theory.params import PAPER, compliances, shear_modulus

__all__ = ["doubling_beta", "converged_up_to", "device_pressure", "amplitude_table", "markdown"]


def doubling_beta(betas, errors, factor: float = 2.0):
    """The beta at which `errors` first reaches `factor` x its value at the smallest beta, by
    linear interpolation of log(error) in log(beta) between the two grid points around it; None
    when it is not reached on the grid or the small-beta error is missing (NaN: a failed case)."""
    b, e = np.asarray(betas, dtype=float), np.asarray(errors, dtype=float)
    order = np.argsort(b)
    b, e = b[order], e[order]
    if b.size < 2 or not np.isfinite(e[0]) or e[0] <= 0:
        return None
    target = factor * e[0]
    for i in range(1, b.size):
        if not np.isfinite(e[i]):
            return None            # a failed case in between: the crossing cannot be placed
        if e[i] >= target:
            lo, hi = math.log(max(e[i - 1], 1e-300)), math.log(e[i])
            s = 1.0 if hi == lo else (math.log(target) - lo) / (hi - lo)
            return float(math.exp(math.log(b[i - 1]) + s * (math.log(b[i]) - math.log(b[i - 1]))))
    return None


def device_pressure(beta: float) -> float:
    """The inlet pressure amplitude p0 = beta h0/C_W [Pa] of the paper's device (h0 = b0 = 45 um,
    E = 0.59 MPa, nu = 0.45; C_W does not depend on the channel length, so the same for every
    gamma of the paper)."""
    C_W = compliances(PAPER.nu, PAPER.b0, shear_modulus(PAPER.E, PAPER.nu))[0]
    return float(beta) * PAPER.h0 / C_W


def converged_up_to(betas, errors):
    """The largest beta of the run of converged cases (finite errors) from the smallest beta up;
    None when the smallest failed."""
    top = None
    for b, e in sorted(zip(betas, errors)):
        if not np.isfinite(e):
            break
        top = float(b)
    return top


def _grid_beta(beta) -> float:
    """A row's beta as the grid's value: the case recomputes beta from its p0, which may differ in
    the last bits between cases of one grid beta (one column of the table, not two)."""
    return float(f"{float(beta):.10g}")


def amplitude_table(rows, key: str = "rmse_P1") -> list:
    """Per (Wo, gamma) of `rows` (several beta each): {Wo, gamma, betas, errors (key), e0 (at the
    smallest beta), beta_2x (doubling_beta or None), p0_2x_Pa, failed (betas whose case failed),
    beta_ok (converged_up_to), deflection_ok (the wall's largest deflection / h0 there) and
    opening_ok (the smallest opening of the fluid's corner at a clamped end there,
    alefsi.fem.health), when the rows carry them}."""
    cases = {}
    for r in rows:
        cases.setdefault((float(r["Wo"]), float(r["gamma"])), []).append(r)
    out = []
    for (Wo, g), rs in sorted(cases.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        rs = sorted(rs, key=lambda r: float(r["beta"]))
        b = [_grid_beta(r["beta"]) for r in rs]
        e = [float(r[key]) for r in rs]
        b2 = doubling_beta(b, e)
        ok = converged_up_to(b, e)
        d = {_grid_beta(r["beta"]): float(r.get("max_deflection_h0", float("nan"))) for r in rs}
        c = {_grid_beta(r["beta"]): float(r.get("corner_opening", float("nan"))) for r in rs}
        out.append({"Wo": Wo, "gamma": g, "betas": b, "errors": e, "e0": e[0],
                    "beta_2x": b2, "p0_2x_Pa": None if b2 is None else device_pressure(b2),
                    "failed": [x for x, y in zip(b, e) if not np.isfinite(y)],
                    "beta_ok": ok, "deflection_ok": None if ok is None else d.get(ok),
                    "opening_ok": None if ok is None else c.get(ok)})
    return out


def markdown(table, key: str = "rmse_P1") -> str:
    """The amplitude table as markdown: one row per case."""
    betas = sorted({x for t in table for x in t["betas"]})
    head = " | ".join(f"beta={x:g}" for x in betas)
    lines = [f"| gamma | Wo | {head} | beta at 2x | p0 at 2x (paper's device) | converged up to "
             f"beta (max deflection / h0; corner opening) |",
             "|" + "---|" * (len(betas) + 5)]
    for t in table:
        by = dict(zip(t["betas"], t["errors"]))
        cells = " | ".join("failed" if x in t["failed"] else
                           (f"{by[x]:.4f}" if x in by else "-") for x in betas)
        ok = t.get("beta_ok")
        if t["beta_2x"] is None:
            top = max(t["betas"]) if ok is None else ok
            above = [x for x in t["betas"] if ok is not None and x > ok]
            where = ("not reached" if not t["failed"] else
                     "not reached where it converged" if above and set(above) <= set(t["failed"])
                     else "unknown (failed case)")
            two, p = f"> {top:g} ({where})", "-"
        else:
            two, p = f"{t['beta_2x']:.3g}", f"{t['p0_2x_Pa'] / 1e3:.1f} kPa"
        dfl = t.get("deflection_ok")
        st = t.get("opening_ok")
        inside = [f"{v:.3g}" for v in (dfl, st) if v is not None and np.isfinite(v)]
        conv = "none" if ok is None else f"{ok:g}" + (f" ({'; '.join(inside)})" if inside else "")
        lines.append(f"| {t['gamma']:g} | {t['Wo']:g} | {cells} | {two} | {p} | {conv} |")
    lines.append(f"{key}: RMSE over Z of the O(beta) theory against the finite-amplitude FEM; "
                 f"p0 = beta h0/C_W with h0 = b0 = {PAPER.h0 * 1e6:g} um, E = {PAPER.E / 1e6:g} MPa, "
                 f"nu = {PAPER.nu:g} (beta = 0.0034 is p0 = {device_pressure(0.0034) / 1e3:.2f} kPa). "
                 f"Corner opening: the axial distance from the clamped end plane of the interface "
                 f"point {CORNER_SPAN:g} h0 from it, over its distance at rest, the smallest over the "
                 f"cycle (1 at rest; 0: the wall vertical there, the fluid's corner shut).")
    return "\n".join(lines)
