"""summary.json's "si" block: a run's reduced arrays in SI units (Pa, m, m^2/s per unit width) and
the rectified flux in uL/min per mm of width, for a case given in physical units.  Every factor comes
from theory.params (PhysicalCase.pressure_scale, displacement_scale, flux_scale,
flux_uL_per_min_per_mm): the one place of each.  No dolfin import.
"""
from __future__ import annotations

import numpy as np

from theory.params import flux_uL_per_min_per_mm

__all__ = ["si_summary", "si_digest", "si_text", "readable"]

# unit -> the prefixed units a person reads: (smallest value shown in it, factor, name), largest first
_PREFIXES = {"m": ((1e-3, 1e-3, "mm"), (1e-6, 1e-6, "um"), (1e-9, 1e-9, "nm"), (0.0, 1e-12, "pm")),
             "Pa": ((1e3, 1e3, "kPa"), (1.0, 1.0, "Pa"), (1e-3, 1e-3, "mPa"), (0.0, 1e-6, "uPa")),
             "uL/min per mm": ((1e-2, 1.0, "uL/min per mm"), (1e-5, 1e-3, "nL/min per mm"),
                               (0.0, 1e-6, "pL/min per mm"))}


def readable(value: float, unit: str) -> str:
    """value [unit] with the prefix that reads, 4 significant digits: readable(8.9e-11, "m") is
    '89 pm' (not '8.9e-05 um'), readable(-8.412, "Pa") '-8.412 Pa'; zero in the unit itself."""
    v = float(value)
    if v == 0.0:
        return f"0 {unit}"
    for smallest, factor, name in _PREFIXES[unit]:
        if abs(v) >= smallest:
            return f"{v / factor:.4g} {name}"
    return f"{v:.4g} {unit}"              # a NaN


def si_summary(case, result, Q_in_harmonic, Q_out_harmonic, Q1_in: float, Q1_out: float):
    """summary.json's "si" block (None for a case given by its groups only: no physical units).

    result: alefsi.output.results.RunResult (scaled arrays); Q_*_harmonic: [re, im] of Q; Q1_*: <Q>/beta."""
    pc = case.physical
    if pc is None:
        return None
    beta = case.beta
    p, u, q = pc.pressure_scale, pc.displacement_scale, pc.flux_scale
    q_in, q_out = Q1_in * beta * q, Q1_out * beta * q
    arr = lambda x: np.asarray(x, dtype=float)
    return {
        "units": {"Z_m": "m", "P_mean_Pa": "Pa", "P_harmonic_Pa": "Pa", "U_mean_m": "m",
                  "U_T0_m": "m", "Q_harmonic_m2_s": "m^2/s per unit width",
                  "Q_mean_m2_s": "m^2/s per unit width", "Q_mean_uL_min_per_mm": "uL/min per mm"},
        "scales": {"pressure_Pa": p, "displacement_m": u, "flux_m2_s": q, "length_m": pc.l,
                   "period_s": 2 * np.pi / pc.omega},
        "Z_m": arr(result.Z) * pc.l,
        "P_mean_Pa": arr(result.P1_sim) * beta * p,
        "P_harmonic_Pa_re": result.P0_sim.real * p, "P_harmonic_Pa_im": result.P0_sim.imag * p,
        "UY_mean_m": arr(result.UY1_sim) * beta * u, "UZ_mean_m": arr(result.UZ1_sim) * beta * u,
        "UY_T0_m": arr(result.UY_T0) * u, "UZ_T0_m": arr(result.UZ_T0) * u,
        "Q_in_harmonic_m2_s": list(arr(Q_in_harmonic) * q),
        "Q_out_harmonic_m2_s": list(arr(Q_out_harmonic) * q),
        "Q_in_mean_m2_s": q_in, "Q_out_mean_m2_s": q_out,
        "Q_in_mean_uL_min_per_mm": flux_uL_per_min_per_mm(q_in),
        "Q_out_mean_uL_min_per_mm": flux_uL_per_min_per_mm(q_out),
    }


def si_digest(pc, beta: float, Z, P1, Q1: float, UY1=None, UY_T0=None, P0=None) -> dict:
    """The few numbers of a streaming result a person reads, in a device's units: the largest mean
    pressure <p> [Pa] and where [m], the rectified flux <q> [uL/min per mm of width and m^2/s], the
    largest mean and T = 0 wall deflections [um], the inlet pressure amplitude [Pa].  Scaled inputs:
    P1 = <P>/beta, Q1 = <Q>/beta, UY1 = <U_Y>/beta, UY_T0 = U_Y at T = 0, P0 = the first harmonic."""
    P1 = np.asarray(P1, dtype=float)
    i = int(np.argmax(np.abs(P1)))
    p, u, q = pc.pressure_scale, pc.displacement_scale, pc.flux_scale
    out = {"P_mean_max_Pa": float(P1[i]) * beta * p, "at_z_m": float(np.asarray(Z)[i]) * pc.l,
           "P_mean_extreme": "max" if P1[i] >= 0 else "min",
           "Q_mean_m2_s": Q1 * beta * q, "Q_mean_uL_min_per_mm": flux_uL_per_min_per_mm(Q1 * beta * q)}
    if UY1 is not None:
        out["UY_mean_max_um"] = float(np.max(np.abs(np.asarray(UY1)))) * beta * u * 1e6
    if UY_T0 is not None:
        out["UY_T0_max_um"] = float(np.max(np.abs(np.asarray(UY_T0)))) * u * 1e6
    if P0 is not None:
        out["P_amplitude_inlet_Pa"] = float(np.abs(np.asarray(P0)[0])) * p
    return out


def si_text(d: dict) -> str:
    """si_digest as one line: the extreme of <p> named as what it is (max or min), each quantity in
    a unit that reads (readable)."""
    parts = [f"{d.get('P_mean_extreme', 'max')} <p> = {readable(d['P_mean_max_Pa'], 'Pa')} at "
             f"z = {readable(d['at_z_m'], 'm')}",
             f"<q> = {readable(d['Q_mean_uL_min_per_mm'], 'uL/min per mm')} "
             f"({d['Q_mean_m2_s']:.4g} m^2/s)"]
    if "UY_mean_max_um" in d:
        parts.append(f"max |<u_y>| = {readable(d['UY_mean_max_um'] * 1e-6, 'm')}")
    if "UY_T0_max_um" in d:
        parts.append(f"max |u_y| at T = 0: {readable(d['UY_T0_max_um'] * 1e-6, 'm')}")
    return "; ".join(parts)
