"""A device in physical units, end to end: the dimensional flags and the SI outputs of a run.

    add_dimensional_flags(parser)  --h0 --b0 --l --E|--G --nu --rho-f --mu-f --omega --p0 [--q0]
                                   --rho-s (SI), shared by `theory params`, `simulate`, `compare`
    physical_case(args)            the theory.params.PhysicalCase they give (None when none given),
                                   validated with the flags' names
    si_summary(case, ...)          summary.json's "si" block: the reduced arrays in Pa, m, m^2/s per
                                   unit width and the rectified flux in uL/min per mm of width

Every conversion factor comes from theory.params (PhysicalCase.pressure_scale, displacement_scale,
flux_scale and flux_uL_per_min_per_mm): the one place of each.  No dolfin import.
"""
from __future__ import annotations

import numpy as np

from alefsi.errors import CLIError
from .inputs import finite_positive, fmt, poisson

__all__ = ["DIMENSIONAL_FLAGS", "add_dimensional_flags", "physical_case", "given_dimensional",
           "si_summary"]

# flag (without --) -> (PhysicalCase field, help)
DIMENSIONAL_FLAGS = {
    "h0": ("h0", "channel height [m]"),
    "b0": ("b0", "elastic layer thickness [m]"),
    "l": ("l", "channel length [m]"),
    "E": ("E", "Young's modulus of the layer [Pa] (or --G)"),
    "G": ("G", "shear modulus of the layer [Pa] (or --E)"),
    "nu": ("nu", "Poisson ratio of the layer"),
    "rho-f": ("rho_f", "fluid density [kg/m^3]"),
    "mu-f": ("mu_f", "fluid viscosity [Pa s]"),
    "omega": ("omega", "angular frequency of the inlet pressure [rad/s]"),
    "p0": ("p0", "inlet pressure amplitude [Pa]"),
    "q0": ("q0", "flow-rate amplitude per unit width [m^2/s] (flow control; theory only)"),
    "rho-s": ("rho_s", "solid density [kg/m^3] (default 1000)"),
}
_REQUIRED = ("h0", "b0", "l", "nu", "rho-f", "mu-f", "omega")


def _dest(flag: str) -> str:
    return flag.replace("-", "_")


def add_dimensional_flags(parser, *, skip=(), flow: bool = False, title: str | None = None) -> None:
    """The dimensional flags on `parser` (skip: flags the parser already has; flow: offer --q0)."""
    g = parser.add_argument_group(title or "a device in physical units (SI; instead of the "
                                  "dimensionless groups)")
    for flag, (_, hlp) in DIMENSIONAL_FLAGS.items():
        if flag in skip or (flag == "q0" and not flow):
            continue
        g.add_argument("--" + flag, dest=_dest(flag), type=float, default=None, help=hlp)


def given_dimensional(args) -> list:
    """The dimensional flags given on the command line ('--h0', ...)."""
    out = []
    for flag in DIMENSIONAL_FLAGS:
        if flag == "nu":                      # also a dimensionless flag of `simulate`
            continue
        if getattr(args, _dest(flag), None) is not None:
            out.append("--" + flag)
    return out


def physical_case(args, *, flow: bool = False):
    """The PhysicalCase of the dimensional flags, or None when none is given (--nu alone is not a
    device).  Missing or bad values are a CLIError naming the flags."""
    if not given_dimensional(args):
        return None
    from theory.params import PhysicalCase
    val = {flag: getattr(args, _dest(flag), None) for flag in DIMENSIONAL_FLAGS}
    missing = [f"--{f}" for f in _REQUIRED if val[f] is None]
    if (val["E"] is None) == (val["G"] is None):
        missing.append("exactly one of --E, --G" if val["E"] is not None else "--E or --G")
    if (val["p0"] is None) == (val.get("q0") is None):
        missing.append("exactly one of --p0, --q0" if val["p0"] is not None
                       else ("--p0 or --q0" if flow else "--p0"))
    if missing:
        raise CLIError(f"a device in physical units: missing {', '.join(missing)}")
    for flag, v in val.items():
        if v is not None and flag != "nu":
            finite_positive("--" + flag, v)
    poisson("--nu", val["nu"])
    for a in ("h0", "b0"):
        if not val[a] < val["l"]:
            raise CLIError(f"--{a} {fmt(val[a])} must be smaller than --l {fmt(val['l'])} (a slender "
                           f"channel: {a}/l < 1)")
    kw = {field: val[flag] for flag, (field, _) in DIMENSIONAL_FLAGS.items() if val[flag] is not None}
    try:
        return PhysicalCase(**kw)
    except ValueError as exc:                    # not expected after the checks above
        raise CLIError(f"dimensional flags: {exc}") from None


# --------------------------------------------------------------------------- SI outputs
def si_summary(case, result, Q_in_harmonic, Q_out_harmonic, Q1_in: float, Q1_out: float):
    """summary.json's "si" block (None for a case given by its groups only: no physical units).

    result: alefsi.output.results.RunResult (scaled arrays); Q_*_harmonic: [re, im] of Q; Q1_*: <Q>/beta."""
    pc = case.physical
    if pc is None:
        return None
    from theory.params import flux_uL_per_min_per_mm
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
