"""Comparisons of archives with the theory and with each other (`alefsi compare`), and of a run's
RMSEs with the paper's claims and the bounds our own measurements justify (`reproduce --check`).
No dolfin here.
"""
from __future__ import annotations

import numpy as np

import theory
from alefsi.output.rmse import PAPER_CLAIMS, QUANTITIES, UNKNOWN_RESTRICTION, theory_curves

from .archive import PROFILE_STATIONS, Reduced

__all__ = ["differences", "theory_reduced", "JUSTIFIED_BOUNDS", "claim_rows"]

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
