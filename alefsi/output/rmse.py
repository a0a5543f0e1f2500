"""The RMSEs of a run against the theory (the paper's Results section), computed for every method's
summary.json, and the paper's stated values (the one place of them).

    rmse_P     : P(Z,T)/p0 over every station and step of the last cycle vs Re[P0a(Z) e^{iT}]  (paper <= 0.006)
    rmse_UY0/UZ0: U_Y, U_Z at T = 0 (end of the last cycle) vs Re[UY0a], Re[UZ0a]             (paper <= 0.007)
    rmse_P1    : <P>/(beta p0) vs the streaming pressure <P1>                                    (paper <= 0.03)
    rmse_UY1/UZ1: <U_Y>/beta, <U_Z>/beta vs the streaming displacements                          (paper <= 0.02)
numpy and the theory only (no dolfin).
"""
from __future__ import annotations

import numpy as np

import theory

__all__ = ["theory_curves", "rmse", "compare_with_theory", "INTERIOR", "PAPER_RMSE", "QUANTITIES",
           "PAPER_CLAIMS", "UNKNOWN_RESTRICTION"]

INTERIOR = (0.15, 0.85)      # Z range of the "interior" RMSEs (clamping layers excluded)

# --------------------------------------------------------------------------- what the paper claims
UNKNOWN_RESTRICTION = "paper's restriction unknown"
# The paper states one "maximum root-mean-squared error ~ value across all simulations shown" per
# figure and never says over which stations or phases it was taken.  claim -> (value, where, note).
PAPER_CLAIMS = {
    "P": (0.006, "Sec. IV.A, Fig. 5", "it plots 0 <= Z <= 1 at 5 phases; clamping has a negligible "
                                      "effect on the pressure (Sec. V)"),
    "U0": (0.007, "Sec. IV.A, Fig. 9", "the clamped inlet makes a local disagreement (Sec. IV.A)"),
    "P1": (0.03, "Sec. IV.B, Fig. 11", "it plots 0 <= Z <= 1"),
    "U1": (0.02, "Sec. IV.B, Fig. 12", "<U_Z>/beta agrees only for Z >~ 0.5 (Sec. IV.B)"),
}
# our RMSE key -> (what is compared, the restriction we use, the paper's claim it is set against)
_WHOLE, _INNER = "whole channel 0 <= Z <= 1", f"interior {INTERIOR[0]:g} <= Z <= {INTERIOR[1]:g}"
QUANTITIES = {
    "rmse_P": ("P(Z,T) vs Re[P0a e^{iT}]", f"{_WHOLE}, every step of the last cycle", "P"),
    "rmse_UY0": ("U_Y at T = 0 vs Re[UY0a]", f"{_WHOLE}, T = 0", "U0"),
    "rmse_UY0_interior": ("U_Y at T = 0 vs Re[UY0a]", f"{_INNER}, T = 0", "U0"),
    "rmse_UZ0": ("U_Z at T = 0 vs Re[UZ0a]", f"{_WHOLE}, T = 0", "U0"),
    "rmse_UZ0_interior": ("U_Z at T = 0 vs Re[UZ0a]", f"{_INNER}, T = 0", "U0"),
    "rmse_P1": ("<P>/beta vs <P1>", f"{_WHOLE}, last cycle", "P1"),
    "rmse_UY1": ("<U_Y>/beta vs theory", f"{_WHOLE}, last cycle", "U1"),
    "rmse_UY1_interior": ("<U_Y>/beta vs theory", f"{_INNER}, last cycle", "U1"),
    "rmse_UZ1": ("<U_Z>/beta vs theory", f"{_WHOLE}, last cycle", "U1"),
    "rmse_UZ1_interior": ("<U_Z>/beta vs theory", f"{_INNER}, last cycle", "U1"),
}
PAPER_RMSE = {k: PAPER_CLAIMS[c][0] for k, (_, _, c) in QUANTITIES.items()}   # the paper's values


def rmse(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"rmse: shapes differ {a.shape} vs {b.shape}")
    return float(np.sqrt(np.mean((a - b) ** 2)))


def theory_curves(d, Z, variant: str = "paper") -> dict:
    """Theory at stations Z for the Dimensionless set d (primary phasors, streaming P1, UY1, UZ1)."""
    return theory.for_case(d, Z=np.asarray(Z, dtype=float), variant=variant)


def compare_with_theory(case, result, variant: str = "paper") -> dict:
    """RMSEs of a RunResult (alefsi.output.results) against the theory for case.groups (module docstring);
    variant: the paper's equations or the published script's (theory.variants)."""
    th = theory_curves(case.groups, result.Z, variant)
    spc = result.steps_per_cycle
    T = result.times[-spc:]
    P_th = np.real(th["P0a"][None, :] * np.exp(1j * T)[:, None])
    # T = 0 is the end of the last cycle (t = 2 pi N)
    phase = np.exp(1j * result.times[-1])
    inner = (result.Z >= INTERIOR[0]) & (result.Z <= INTERIOR[1])
    return {
        "rmse_P": rmse(result.P[-spc:], P_th),
        "rmse_UY0": rmse(result.UY_T0, np.real(th["UY0a"] * phase)),
        "rmse_UZ0": rmse(result.UZ_T0, np.real(th["UZ0a"] * phase)),
        "rmse_P1": rmse(result.P1_sim, th["P1"]),
        "rmse_UY1": rmse(result.UY1_sim, th["UY1"]),
        "rmse_UZ1": rmse(result.UZ1_sim, th["UZ1"]),
        "rmse_P0a_harmonic": float(np.sqrt(np.mean(np.abs(result.P0_sim - th["P0a"]) ** 2))),
        # the same without the clamped-end layers (theory ignores clamping; paper Sec. results)
        "interior_Z": list(INTERIOR),
        "rmse_UY0_interior": rmse(result.UY_T0[inner], np.real(th["UY0a"] * phase)[inner]),
        "rmse_UZ0_interior": rmse(result.UZ_T0[inner], np.real(th["UZ0a"] * phase)[inner]),
        "rmse_UY1_interior": rmse(result.UY1_sim[inner], th["UY1"][inner]),
        "rmse_UZ1_interior": rmse(result.UZ1_sim[inner], th["UZ1"][inner]),
        "paper_max": {"rmse_P": PAPER_RMSE["rmse_P"], "rmse_UY0/UZ0": PAPER_RMSE["rmse_UY0"],
                      "rmse_P1": PAPER_RMSE["rmse_P1"], "rmse_UY1/UZ1": PAPER_RMSE["rmse_UY1"]},
        "theory_variant": variant,
        "theory": {"kappa": [th["kappa"].real, th["kappa"].imag], "P1": th["P1"], "Q1": th["Q1"],
                   "P0a_re": th["P0a"].real, "P0a_im": th["P0a"].imag, "UY1": th["UY1"],
                   "UZ1": th["UZ1"]},
    }
