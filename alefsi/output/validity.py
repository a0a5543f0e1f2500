"""The checks of a finished run, for every method (docs/validity.md): what the numbers themselves
say about whether this answer is the theory's.

    finite       a NaN or Inf in a reduced result: the run failed (NonFiniteResult, exit 1)
    flux         (time domain) the mean fluxes through inlet and outlet differ: not periodic yet
    disagree     the FEM's <P>/beta or first harmonic is far from the theory's
    backflow     (perturbation) the measured part of <P>/beta the outlet backflow term drives
With the pre-run checks of alefsi.config.validate they make summary.json's "validity" verdict.
"""
from __future__ import annotations

import numpy as np

from alefsi.config.validate import Check
from alefsi.errors import SolverError

__all__ = ["NonFiniteResult", "check_finite", "result_checks", "FLUX_REL", "FLUX_ABS"]

FLUX_REL, FLUX_ABS = 0.1, 2e-3          # |<Q>_in - <Q>_out|/beta beyond both: not periodic
DISAGREE_P1 = (0.25, 1.0)               # rmse(<P>/beta) / max|<P1>|: caution, outside
DISAGREE_P = (0.05, 0.2)                # rmse(P(Z,T)/p0): caution, outside
BACKFLOW_SHARE = (0.25, 0.5)            # rms(backflow part)/rms(<P>/beta): caution, outside


class NonFiniteResult(SolverError):
    """A run whose reduced results hold NaN or Inf: it failed, whatever its solver said."""


def check_finite(result) -> None:
    """NonFiniteResult naming the arrays with NaN/Inf (the run failed: exit 1, never exit 0)."""
    bad = [k for k in ("P", "UY", "UZ", "Q_in", "Q_out", "P1_sim", "UY1_sim", "UZ1_sim")
           if getattr(result, k, None) is not None and not np.all(np.isfinite(getattr(result, k)))]
    if result.P0_sim is not None and not np.all(np.isfinite(result.P0_sim)):
        bad.append("P0_sim")
    if bad:
        raise NonFiniteResult(f"the result holds NaN/Inf ({', '.join(bad)}): the model diverged for "
                              f"this case (outside its range? see the warnings and docs/validity.md)")


def _band(value: float, limits) -> str:
    return "outside" if value > limits[1] else ("caution" if value > limits[0] else "")


def result_checks(method: str, case, result, rmse: dict, backflow_P1=None) -> list:
    """The checks of a finished run ([Check]); backflow_P1: the part of <P>/beta the outlet
    backflow term drives, at the stations (perturbation method)."""
    out = []
    spc = result.steps_per_cycle
    q_in, q_out = (float(np.mean(q[-spc:])) / case.beta for q in (result.Q_in, result.Q_out))
    if method == "time":
        gap = abs(q_in - q_out)
        if gap > FLUX_ABS and gap > FLUX_REL * max(abs(q_in), abs(q_out)):
            out.append(Check("flux", "caution", f"the mean flux <Q>/beta is {q_in:.4g} through the "
                             f"inlet and {q_out:.4g} through the outlet: a periodic state has one value, "
                             f"so the run is not periodic yet and its streaming results carry the "
                             f"transient (more cycles)"))
    th = rmse.get("theory", {}) if isinstance(rmse, dict) else {}
    if "rmse_P1" in rmse and "P1" in th:
        p1max = float(np.max(np.abs(th["P1"])))
        rel = rmse["rmse_P1"] / max(p1max, 1e-12)
        sev = _band(rel, DISAGREE_P1)
        if sev:
            out.append(Check("disagree", sev, f"the FEM's <P>/beta differs from the theory's <P1> by "
                             f"rmse {rmse['rmse_P1']:.3g}, {100 * rel:.0f} % of max|<P1>| = {p1max:.3g}"))
    if "rmse_P" in rmse:
        sev = _band(rmse["rmse_P"], DISAGREE_P)
        if sev:
            out.append(Check("disagree", sev, f"the FEM's primary pressure P(Z,T) differs from the "
                             f"theory's by rmse {rmse['rmse_P']:.3g} of p0"))
    part = backflow_P1
    if part is not None:
        share = float(np.sqrt(np.mean(np.square(part))) /
                      max(np.sqrt(np.mean(np.square(result.P1_sim))), 1e-300))
        sev = _band(share, BACKFLOW_SHARE)
        if sev:
            out.append(Check("backflow", sev, f"<P>/beta here is {100 * share:.0f} % the outlet backflow "
                             f"term's mean (rms of its part / rms of the whole); the theory has no such "
                             f"term (--no-backflow removes it)"))
    return out
