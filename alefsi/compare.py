"""Theory vs simulation (the RMSEs quoted in the paper's Results section).

    rmse_P     : P(Z,T)/p0 over every station and step of the last cycle vs Re[P0a(Z) e^{iT}]  (paper <= 0.006)
    rmse_UY0/UZ0: U_Y, U_Z at T = 0 (end of the last cycle) vs Re[UY0a], Re[UZ0a]             (paper <= 0.007)
    rmse_P1    : <P>/(beta p0) vs the streaming pressure <P1>                                    (paper <= 0.03)
    rmse_UY1/UZ1: <U_Y>/beta, <U_Z>/beta vs the streaming displacements                          (paper <= 0.02)
The theory is imported lazily (numpy only; no dolfin here).
"""
from __future__ import annotations

import numpy as np

__all__ = ["theory_curves", "rmse", "compare_with_theory", "INTERIOR"]

INTERIOR = (0.15, 0.85)      # Z range of the "interior" RMSEs (clamping layers excluded)


def rmse(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"rmse: shapes differ {a.shape} vs {b.shape}")
    return float(np.sqrt(np.mean((a - b) ** 2)))


def theory_curves(d, Z) -> dict:
    """Theory at stations Z for the Dimensionless set d (primary phasors, streaming P1, UY1, UZ1)."""
    import theory
    return theory.for_case(d, Z=np.asarray(Z, dtype=float))


def compare_with_theory(case, result) -> dict:
    """RMSEs of a RunResult against the theory for case.groups (see module docstring)."""
    th = theory_curves(case.groups, result.Z)
    spc = int(result.summary.get("numerics", {}).get("steps_per_cycle", 0)) or _spc(result)
    T = result.times[-spc:]
    P_th = np.real(th["P0a"][None, :] * np.exp(1j * T)[:, None])
    # T = 0 is the end of the last cycle (t = 2 pi N)
    T_end = result.times[-1]
    phase = np.exp(1j * T_end)
    inner = (result.Z >= INTERIOR[0]) & (result.Z <= INTERIOR[1])
    out = {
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
        "paper_max": {"rmse_P": 0.006, "rmse_UY0/UZ0": 0.007, "rmse_P1": 0.03, "rmse_UY1/UZ1": 0.02},
        "theory": {"kappa": [th["kappa"].real, th["kappa"].imag], "P1": th["P1"], "Q1": th["Q1"],
                   "P0a_re": th["P0a"].real, "P0a_im": th["P0a"].imag, "UY1": th["UY1"],
                   "UZ1": th["UZ1"]},
    }
    return out


def _spc(result) -> int:
    dt = result.times[1] - result.times[0]
    return int(round(2 * np.pi / dt))
