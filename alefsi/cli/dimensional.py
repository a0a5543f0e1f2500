"""A device in physical units, end to end: the dimensional flags and the SI outputs of a run.

    add_dimensional_flags(parser)  --h0 --b0 --l --E|--G --nu --rho-f --mu-f --omega --p0 [--q0]
                                   --rho-s (SI), shared by `theory params`, `simulate`, `compare`
    physical_case(args)            the theory.params.PhysicalCase they give (None when none given),
                                   validated with the flags' names

Every conversion factor comes from theory.params (PhysicalCase.pressure_scale, displacement_scale,
flux_scale and flux_uL_per_min_per_mm): the one place of each.  No dolfin import.
"""
from __future__ import annotations

from alefsi.errors import CLIError
from theory.params import PhysicalCase

from .inputs import finite_positive, fmt, poisson

__all__ = ["DIMENSIONAL_FLAGS", "add_dimensional_flags", "physical_case", "given_dimensional"]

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
    "q0": ("q0", "flow-rate amplitude per unit width [m^2/s] (flow control, Appendix B: instead of "
                 "--p0)"),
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
    device).  Missing or bad values are a CLIError naming the flags; so is a --control that
    contradicts the load given (--control flow takes --q0, --control pressure --p0)."""
    if not given_dimensional(args):
        return None
    val = {flag: getattr(args, _dest(flag), None) for flag in DIMENSIONAL_FLAGS}
    control = getattr(args, "control", None)
    if control == "flow" and val["p0"] is not None and val.get("q0") is None:
        raise CLIError("--control flow imposes the flow rate: give its amplitude --q0 [m^2/s per unit "
                       "width] instead of --p0 (or drop --control flow for pressure control)")
    if control == "pressure" and val.get("q0") is not None:
        raise CLIError("--control pressure imposes the inlet pressure: give --p0 [Pa] instead of --q0 "
                       "(or --control flow)")
    for pair in (("E", "G"), ("p0", "q0")):
        if all(val.get(f) is not None for f in pair):
            raise CLIError(f"a device in physical units takes one of --{pair[0]}, --{pair[1]}, not "
                           f"both: drop one")
    missing = [f"--{f}" for f in _REQUIRED if val[f] is None]
    if val["E"] is None and val["G"] is None:
        missing.append("--E or --G")
    if val["p0"] is None and val.get("q0") is None:
        missing.append("--p0 or --q0" if flow else "--p0")
    if missing:
        raise CLIError(f"a device in physical units: missing {', '.join(missing)}")
    for flag, v in val.items():
        if v is not None and flag != "nu":
            finite_positive("--" + flag, v)
    poisson("--nu", val["nu"], device=True)      # an incompressible layer is a device (nu = 0.5)
    for a in ("h0", "b0"):
        if not val[a] < val["l"]:
            raise CLIError(f"--{a} {fmt(val[a])} must be smaller than --l {fmt(val['l'])} (a slender "
                           f"channel: {a}/l < 1)")
    kw = {field: val[flag] for flag, (field, _) in DIMENSIONAL_FLAGS.items() if val[flag] is not None}
    try:
        return PhysicalCase(**kw)
    except ValueError as exc:                    # not expected after the checks above
        raise CLIError(f"dimensional flags: {exc}") from None
