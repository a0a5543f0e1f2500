"""Comparisons: theory vs simulation (the RMSEs of the paper's Results section), and archives vs
theory or each other (`alefsi compare`).  The one place of the paper's stated RMSE bounds.

    rmse_P     : P(Z,T)/p0 over every station and step of the last cycle vs Re[P0a(Z) e^{iT}]  (paper <= 0.006)
    rmse_UY0/UZ0: U_Y, U_Z at T = 0 (end of the last cycle) vs Re[UY0a], Re[UZ0a]             (paper <= 0.007)
    rmse_P1    : <P>/(beta p0) vs the streaming pressure <P1>                                    (paper <= 0.03)
    rmse_UY1/UZ1: <U_Y>/beta, <U_Z>/beta vs the streaming displacements                          (paper <= 0.02)
The theory is imported lazily (numpy only; no dolfin here).
"""
from __future__ import annotations

import numpy as np

__all__ = ["theory_curves", "rmse", "compare_with_theory", "INTERIOR", "PAPER_RMSE", "differences",
           "theory_reduced", "QUANTITIES", "PAPER_CLAIMS", "JUSTIFIED_BOUNDS", "claim_rows",
           "UNKNOWN_RESTRICTION"]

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
# Bounds we can justify, per preset: what correct runs of that preset measured, with the source.
# Quantities without an entry are not checked (whole-channel displacements: the clamped ends, which
# the theory's foundation model does not satisfy, dominate them at every resolution we ran).
_FAST12 = "fast on all 12 paper cases (bench/results/simulation.md, Acceptance)"
JUSTIFIED_BOUNDS = {
    "fast": {"rmse_P": (0.015, f"max 0.0114, {_FAST12}"),
             "rmse_P1": (0.04, f"max 0.0373 (Wo = 3, gamma = 0.5, eps_f Wo^2 = 0.39), {_FAST12}"),
             "rmse_UY0_interior": (0.02, "max 0.0168 with fast on all 12 paper cases "
                                         "(bench/results/reproduce_check.md)"),
             "rmse_UZ0_interior": (0.02, "max 0.0116 with fast on all 12 paper cases "
                                         "(bench/results/reproduce_check.md)")},
    "quick": {"rmse_P": (0.05, "measured 0.026 at Wo = 2, gamma = 1 (tests/test_sim_theory.py)"),
              "rmse_P1": (0.04, "measured 0.011 at Wo = 2, gamma = 1 (tests/test_sim_theory.py)")},
}


def claim_rows(label: str, rm: dict, preset_name: str) -> list:
    """One row per RMSE of a run: label, key, quantity, restriction, value, the paper's value,
    where and its restriction note, our bound and its source (None: not checked), and whether the
    value is within that bound (None: not checked)."""
    bounds = JUSTIFIED_BOUNDS.get(preset_name, {})
    rows = []
    for key, (what, where, claim) in QUANTITIES.items():
        v = rm.get(key)
        if not isinstance(v, (int, float)):
            continue
        value, sec, note = PAPER_CLAIMS[claim]
        bound, why = bounds.get(key, (None, None))
        rows.append({"run": label, "key": key, "quantity": what, "restriction": where,
                     "rmse": float(v), "paper": value, "paper_where": sec,
                     "paper_restriction": UNKNOWN_RESTRICTION, "paper_note": note, "bound": bound,
                     "bound_source": why, "within": None if bound is None else bool(v <= bound)})
    return rows


def rmse(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"rmse: shapes differ {a.shape} vs {b.shape}")
    return float(np.sqrt(np.mean((a - b) ** 2)))


def theory_curves(d, Z, variant: str = "paper") -> dict:
    """Theory at stations Z for the Dimensionless set d (primary phasors, streaming P1, UY1, UZ1)."""
    import theory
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


# --------------------------------------------------------------------------- archives (alefsi compare)
def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.abs(np.asarray(x)) ** 2)))


def _scalar(x, y):
    return None if x is None or y is None else float(abs(x - y))


def differences(a, b) -> dict:
    """RMS differences of every reduction two alefsi.data.archive.Reduced share, on a's stations (b
    interpolated); None where one of them lacks the quantity (flow rates, velocity profiles)."""
    on_a = lambda y: np.interp(a.Z, b.Z, y)                                     # noqa: E731
    out = {"P0 (first harmonic of P/p0)": _rms(a.P0 - (on_a(b.P0.real) + 1j * on_a(b.P0.imag))),
           "P1 = <P>/beta": _rms(a.P1 - on_a(b.P1)),
           "U_Y at T=0": _rms(a.UY_T0 - on_a(b.UY_T0)), "U_Z at T=0": _rms(a.UZ_T0 - on_a(b.UZ_T0)),
           "<U_Y>/beta": _rms(a.UY1 - on_a(b.UY1)), "<U_Z>/beta": _rms(a.UZ1 - on_a(b.UZ1)),
           "Q0 inlet (first harmonic of Q)": _scalar(a.Q0_in, b.Q0_in),
           "Q0 outlet (first harmonic of Q)": _scalar(a.Q0_out, b.Q0_out),
           "<Q>/beta inlet (theory <Q1>)": _scalar(a.Q1_in, b.Q1_in),
           "<Q>/beta outlet (theory <Q1>)": _scalar(a.Q1_out, b.Q1_out)}
    for name in ("in", "mid", "out"):
        key = f"V_Z(Y) first harmonic, {name}"
        va, vb = a.VZ0.get(name), b.VZ0.get(name)
        if va is None or vb is None:
            out[key] = None
            continue
        re, im = (np.interp(a.Y, b.Y, f(vb)) for f in (np.real, np.imag))
        out[key] = _rms(va - (re + 1j * im))
    return out


def theory_reduced(d, Z, Y=None):
    """The theory's counterparts of every reduction (an alefsi.data.archive.Reduced) for Dimensionless d:
    the curves at Z, the flow-rate harmonic Q0a at Z = 0, 1 and <Q1>, and (Y given) the Womersley
    profile of V_Z's first harmonic, VZ0a(Y, Z) = phi(Y; Wo) (-P0a'(Z)), at Z = 0, 1/2, 1."""
    import theory
    from .archive import PROFILE_STATIONS, Reduced
    th = theory_curves(d, Z)
    r = Reduced(Z=th["Z"], P0=th["P0a"], P1=th["P1"], UY1=th["UY1"], UZ1=th["UZ1"],
                UY_T0=np.real(th["UY0a"]), UZ_T0=np.real(th["UZ0a"]), meta={"source": "theory"})
    stations = [z for _, z in PROFILE_STATIONS.values()]
    pr = theory.primary(d.Wo, d.gamma, d.theta, d.vartheta, control=d.control, Z=stations)
    r.Q0_in, r.Q0_out = complex(pr.Q0a[0]), complex(pr.Q0a[-1])
    r.Q1_in = r.Q1_out = float(th["Q1"])
    if Y is not None:
        r.Y = np.asarray(Y, dtype=float)
        phi = theory.womersley.profiles(d.Wo, r.Y)[0]
        for (name, _), dP in zip(PROFILE_STATIONS.values(), pr.dP0a):
            r.VZ0[name] = phi * (-dP)
    return r
