"""Checks of a (Case, Numerics) pair before any mesh is built: resolution warnings with the numbers.

Hard errors (bad physical ranges) are raised by the dataclasses themselves (theory.params,
alefsi.case).  Here: warnings where the run would still work but the answer may not mean what the
user thinks:
  - beta > 0.05: the O(beta) theory the simulation is compared with no longer applies;
  - the Stokes layer (thickness sqrt(2 nu_f/omega) = sqrt(2) h0/Wo) resolved by fewer than MIN_CELLS_STOKES fluid cells;
  - the pressure's axial decay/oscillation length (~ l/|kappa|) resolved by fewer than
    MIN_CELLS_WAVE cells along Z;
  - fewer than MIN_STEPS_PER_CYCLE time steps per cycle.
No dolfin import.
"""
from __future__ import annotations

import warnings

import numpy as np

__all__ = ["resolution_warnings", "warn_resolution", "ResolutionWarning", "BETA_MAX_THEORY",
           "MIN_CELLS_STOKES", "MIN_CELLS_WAVE", "MIN_STEPS_PER_CYCLE"]

BETA_MAX_THEORY = 0.05
MIN_CELLS_STOKES = 2.0
MIN_CELLS_WAVE = 8.0
MIN_STEPS_PER_CYCLE = 20


class ResolutionWarning(UserWarning):
    pass


def _cell_sizes(case, numerics):
    """(dz, dy_fluid): axial and vertical fluid cell sizes the numerics will produce (scaled units)."""
    if numerics.mesh == "structured":          # graded: the largest cells (middle), 1 + a times uniform
        return ((1 + numerics.grade_z) * case.length / numerics.nz,
                (1 + numerics.grade_y) * case.h0 / numerics.ny_fluid)
    # mshr: `resolution` cells across the longest side of the rectangle (mshr's definition)
    h = max(case.length, case.h0 + case.b0) / numerics.resolution
    return h, h


def resolution_warnings(case, numerics) -> list:
    """Human-readable warnings (empty when the setting resolves the physics)."""
    import theory
    g = case.groups
    out = []
    if g.beta > BETA_MAX_THEORY:
        out.append(f"beta = {g.beta:.3g} > {BETA_MAX_THEORY}: the O(beta) theory used for the comparison "
                   f"no longer applies (O(beta^2) effects)")
    dz, dy = _cell_sizes(case, numerics)
    # Stokes layer thickness sqrt(2 nu_f/omega) = sqrt(2) h0/Wo (capped at the gap for small Wo)
    stokes = min(np.sqrt(2.0) * case.h0 / g.Wo, case.h0)
    if stokes / dy < MIN_CELLS_STOKES:
        out.append(f"Stokes layer sqrt(2) h0/Wo = {stokes:.3g} h0 is resolved by {stokes / dy:.2g} fluid cells "
                   f"(dy = {dy:.3g} h0; want >= {MIN_CELLS_STOKES:g}): increase ny_fluid/resolution")
    k = abs(complex(theory.kappa(g.Wo, g.gamma, g.theta, g.vartheta)))
    wave = case.length / max(k, 1.0)                # decay/oscillation length of P0a along z
    if wave / dz < MIN_CELLS_WAVE:
        out.append(f"axial pressure length l/|kappa| = {wave:.3g} h0 (|kappa| = {k:.3g}) is resolved by "
                   f"{wave / dz:.2g} cells (dz = {dz:.3g} h0; want >= {MIN_CELLS_WAVE:g}): increase nz")
    if numerics.steps_per_cycle < MIN_STEPS_PER_CYCLE:
        out.append(f"steps_per_cycle = {numerics.steps_per_cycle} < {MIN_STEPS_PER_CYCLE}: the cycle is "
                   f"under-resolved in time")
    return out


def warn_resolution(case, numerics) -> list:
    """Issue every resolution warning as a ResolutionWarning; return the messages."""
    msgs = resolution_warnings(case, numerics)
    for m in msgs:
        warnings.warn(m, ResolutionWarning, stacklevel=2)
    return msgs
