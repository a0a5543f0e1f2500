"""Checks of a (Case, Numerics) pair before any mesh is built: the model's range and the resolution,
each a `Check` (code, severity, message with the numbers); `verdict` folds them (and the checks of a
finished run, alefsi.output.validity) into one word: ok < caution < outside < failed.  The rules and
the measurements behind their thresholds: docs/validity.md.

Hard errors (bad physical ranges) are raised by the dataclasses themselves (theory.params,
alefsi.config.case).  Here: warnings where the run would still work but the answer may not mean what the
user thinks:
  - beta > 0.05: the O(beta) theory the simulation is compared with no longer applies;
  - the Stokes layer (thickness sqrt(2 nu_f/omega) = sqrt(2) h0/Wo) resolved by fewer than MIN_CELLS_STOKES fluid cells;
  - the pressure's axial decay/oscillation length (~ l/|kappa|) resolved by fewer than
    MIN_CELLS_WAVE cells along Z;
  - fewer than MIN_STEPS_PER_CYCLE time steps per cycle;
and, for the simulation and for `alefsi theory` alike (theory_range_warnings):
  - the reduced Reynolds number eps_f Wo^2 > EPS_WO2_MAX: the lubrication theory assumes it small
    (stress grid, bench/results/stress.md: rmse(<P>/beta) 0.016 at eps_f Wo^2 = 0.28, 0.059 at 0.56,
    0.07-0.5 beyond 1);
  - output stations too coarse for the pressure's axial length 1/|kappa| (large gamma).
No dolfin import.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

import theory

__all__ = ["Check", "verdict", "model_checks", "resolution_checks", "pre_run_checks",
           "resolution_warnings", "theory_range_warnings", "SEVERITIES",
           "BETA_MAX_THEORY", "MIN_CELLS_STOKES", "MIN_CELLS_WAVE", "MIN_STEPS_PER_CYCLE",
           "EPS_WO2_MAX", "MIN_STATIONS_WAVE"]

SEVERITIES = ("ok", "caution", "outside", "failed")
BETA_MAX_THEORY = 0.05
MIN_CELLS_STOKES = 2.0
MIN_CELLS_WAVE = 8.0
MIN_STEPS_PER_CYCLE = 20
EPS_WO2_MAX = 0.3
MIN_STATIONS_WAVE = 4.0


@dataclass(frozen=True)
class Check:
    """One finding: `code` names the rule (docs/validity.md), severity one of SEVERITIES[1:]."""
    code: str
    severity: str
    message: str


def verdict(checks) -> dict:
    """{"verdict": the worst severity ("ok" without findings), "codes": the rules that fired,
    "checks": [{code, severity, message}]} (summary.json's "validity")."""
    checks = list(checks)
    worst = max((SEVERITIES.index(c.severity) for c in checks), default=0)
    return {"verdict": SEVERITIES[worst], "codes": list(dict.fromkeys(c.code for c in checks)),
            "checks": [asdict(c) for c in checks]}


def _cell_sizes(case, numerics):
    """(dz, dy_fluid): axial and vertical fluid cell sizes the numerics will produce (scaled units)."""
    if numerics.mesh == "structured":          # graded: the largest cells (middle), 1 + a times uniform
        return ((1 + numerics.grade_z) * case.length / numerics.nz,
                (1 + numerics.grade_y) * case.h0 / numerics.ny_fluid)
    # mshr: `resolution` cells across the longest side of the rectangle (mshr's definition)
    h = max(case.length, case.h0 + case.b0) / numerics.resolution
    return h, h


def _where(bad, Wo, gamma) -> str:
    """' (k of n cases, e.g. Wo=.., gamma=..)' for sweeps, '' for one case."""
    if bad.size <= 1:
        return ""
    i = int(np.flatnonzero(bad)[0])
    return f" ({int(bad.sum())} of {bad.size} cases, e.g. Wo={Wo[i]:g}, gamma={gamma[i]:g})"


def theory_range_warnings(Wo, gamma, theta, vartheta, eps_f=None, n_stations=None,
                          stations_flag: str = "the number of stations") -> list:
    """Where the lubrication theory leaves its range or its output stations cannot show it.

    Arrays broadcast (a sweep gives one message per kind); eps_f None skips the inertia check
    (unknown geometry); n_stations None skips the station check."""
    Wo, gamma = (np.atleast_1d(np.asarray(x, dtype=float)) for x in (Wo, gamma))
    Wo, gamma, theta, vartheta = np.broadcast_arrays(Wo, gamma, theta, vartheta)
    out = []
    if eps_f is not None:
        re = np.broadcast_to(eps_f, Wo.shape) * Wo ** 2
        bad = re > EPS_WO2_MAX
        if np.any(bad):
            out.append(f"reduced Reynolds number eps_f Wo^2 = {np.max(re[bad]):.3g} > {EPS_WO2_MAX:g}"
                       f"{_where(bad, Wo, gamma)}: the lubrication theory assumes it small (the "
                       f"stress grid measured rmse(<P>/beta) 0.016 at 0.28, 0.059 at 0.56)")
    if n_stations is not None:
        k = np.abs(theory.kappa(Wo, gamma, theta, vartheta))
        per = (1.0 / np.maximum(k, 1e-300)) * (n_stations - 1)      # stations per 1/|kappa|
        bad = per < MIN_STATIONS_WAVE
        if np.any(bad):
            out.append(f"the pressure varies over Z ~ 1/|kappa| = {1 / np.max(k[bad]):.3g} "
                       f"(|kappa| = {np.max(k[bad]):.3g}){_where(bad, Wo, gamma)}: {np.min(per):.2g} "
                       f"output stations per that length (want >= {MIN_STATIONS_WAVE:g}): raise "
                       f"{stations_flag}")
    return out


def resolution_warnings(case, numerics) -> list:
    """Human-readable warnings (empty when the setting resolves the physics)."""
    g = case.groups
    out = []
    if g.beta > BETA_MAX_THEORY:
        out.append(f"beta = {g.beta:.3g} > {BETA_MAX_THEORY}: the O(beta) theory used for the comparison "
                   f"no longer applies (O(beta^2) effects)")
    out += theory_range_warnings(g.Wo, g.gamma, g.theta, g.vartheta, eps_f=g.eps_f)
    dz, dy = _cell_sizes(case, numerics)
    # Stokes layer thickness sqrt(2 nu_f/omega) = sqrt(2) h0/Wo (capped at the gap for small Wo)
    stokes = min(np.sqrt(2.0) * case.h0 / g.Wo, case.h0)
    if stokes / dy < MIN_CELLS_STOKES:
        out.append(f"Stokes layer sqrt(2) h0/Wo = {stokes:.3g} h0 is resolved by {stokes / dy:.2g} fluid cells "
                   f"(dy = {dy:.3g} h0; want >= {MIN_CELLS_STOKES:g}): increase --ny-fluid (mshr: --resolution)")
    k = abs(complex(theory.kappa(g.Wo, g.gamma, g.theta, g.vartheta)))
    wave = case.length / max(k, 1.0)                # decay/oscillation length of P0a along z
    if wave / dz < MIN_CELLS_WAVE:
        out.append(f"axial pressure length l/|kappa| = {wave:.3g} h0 (|kappa| = {k:.3g}) is resolved by "
                   f"{wave / dz:.2g} cells (dz = {dz:.3g} h0; want >= {MIN_CELLS_WAVE:g}): increase --nz (mshr: --resolution)")
    if numerics.steps_per_cycle < MIN_STEPS_PER_CYCLE:
        out.append(f"--steps-per-cycle {numerics.steps_per_cycle} < {MIN_STEPS_PER_CYCLE}: the cycle is "
                   f"under-resolved in time")
    return out
