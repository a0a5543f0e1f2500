"""Case: the physics of one run, in the solver's scaled units.

The solver works in SCALED units h0 = 1, mu_f = 1, omega = 1 (so rho_f = Wo^2, the period is 2 pi and
pressures are in units of mu_f omega).  All conversions between physical quantities and the
dimensionless groups (C_W, theta, vartheta, ...) live in `theory.params`; this module only builds a
scaled `PhysicalCase` and checks that it reproduces the requested groups.

An incompressible layer (nu = 0.5) is a case only as a device (Case.from_physical): the paper's
groups degenerate there (theory.params.INCOMPRESSIBLE_NOTE); its displacement scale is b0 p_c/G
(theory.params.compliance_scale), the FEM needs only 1/K = 1/lambda = 0 (docs/solid.md).

No dolfin import here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

from alefsi.errors import InputError
from theory.params import (
    INCOMPRESSIBLE_NOTE,
    NU_HALF,
    PAPER,
    Dimensionless,
    PhysicalCase,
    check_poisson,
    check_positive,
    compliances,
    paper_eps,
    paper_physical,
)

__all__ = ["Case", "SIUnits", "PAPER_RHO_S_SCALED"]

# The paper's solid density 1000 kg/m^3 in scaled units rho_s h0^2 omega / mu_f.
PAPER_RHO_S_SCALED = PAPER.rho_s * PAPER.h0 ** 2 * PAPER.omega / PAPER.mu_f


def _scale_physical(pc: PhysicalCase) -> PhysicalCase:
    """The same case in units h0 = 1, mu_f = 1, omega = 1 (dynamic similarity)."""
    L, P = pc.h0, pc.mu_f * pc.omega            # length unit, pressure (stress) unit
    rho_unit = pc.mu_f / (pc.h0 ** 2 * pc.omega)  # density unit
    load = {"p0": pc.p0 / P} if pc.p0 is not None else {"q0": pc.q0 / (L ** 2 * pc.omega)}
    return PhysicalCase(h0=1.0, b0=pc.b0 / L, l=pc.l / L, nu=pc.nu, rho_f=pc.rho_f / rho_unit,
                        mu_f=1.0, omega=1.0, rho_s=pc.rho_s / rho_unit, G=pc.shear_modulus / P,
                        **load)


@dataclass(frozen=True)
class Case:
    """One physical case, held as its scaled PhysicalCase (h0 = mu_f = omega = 1).

    Build it with `Case.from_dimensionless(...)`, `Case.from_physical(pc)` or `Case.paper(Wo, gamma)`.
    `physical` keeps the dimensional input when there was one (metadata only).
    """
    scaled: PhysicalCase
    physical: Optional[PhysicalCase] = None
    label: str = ""
    groups: Dimensionless = field(init=False)

    def __post_init__(self):
        s = self.scaled
        for name, want in (("h0", 1.0), ("mu_f", 1.0), ("omega", 1.0)):
            if abs(getattr(s, name) - want) > 1e-12:
                raise InputError(f"Case.scaled must have {name} = 1 (got {getattr(s, name)!r})")
        object.__setattr__(self, "groups", s.dimensionless())
        if self.physical is not None:
            _check_same_groups(self.physical.dimensionless(), self.groups)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_physical(cls, pc: PhysicalCase, label: str = "") -> "Case":
        return cls(scaled=_scale_physical(pc), physical=pc, label=label)

    @classmethod
    def paper(cls, Wo: float, gamma: float) -> "Case":
        """The published dimensional case for (Wo, gamma) (theory.params.paper_physical)."""
        return cls.from_physical(paper_physical(Wo, gamma), label=f"paper Wo={Wo:g} gamma={gamma:g}")

    @classmethod
    def from_dimensionless(cls, Wo: float, gamma: float, beta: float = 0.0034, nu: float = PAPER.nu,
                           eps_f: Optional[float] = None, eps_s: Optional[float] = None,
                           rho_s: float = PAPER_RHO_S_SCALED, label: str = "",
                           control: str = "pressure") -> "Case":
        """Scaled case with the requested groups.

        eps_f defaults to the paper's h0/l at this gamma, eps_s to eps_f (b0 = h0); rho_s is the
        scaled solid density rho_s h0^2 omega/mu_f (default: the paper's 1000 kg/m^3, ~0.3037).
        control="flow": the inlet flow-rate amplitude q0 is imposed (Appendix B); beta is then based
        on the pressure scale p_c = mu_f q0/(eps_f h0^2) (perturbation method only).
        """
        if control not in ("pressure", "flow"):
            raise InputError(f"control must be 'pressure' or 'flow' (got {control!r})")
        for name, v in (("Wo", Wo), ("gamma", gamma), ("beta", beta), ("rho_s", rho_s)):
            check_positive(name, v)
        if nu == NU_HALF:
            raise InputError(f"nu = 0.5 cannot be given with the groups (Wo, gamma, beta): "
                             f"{INCOMPRESSIBLE_NOTE}; give the device in physical units "
                             f"(Case.from_physical; simulate --h0 --b0 --l --E --nu 0.5 --rho-f "
                             f"--mu-f --omega --p0)")
        check_poisson(nu)
        if eps_f is None:
            eps_f = float(paper_eps(gamma))
        if eps_s is None:
            eps_s = eps_f
        l = 1.0 / eps_f
        b0 = eps_s * l
        # gamma = C_W l^2 mu omega / h0^3 fixes the target compliance C_W; C_W is proportional to 1/G.
        C_W_target = gamma / l ** 2
        C_W_unit_G = compliances(nu, b0, 1.0)[0]
        G = C_W_unit_G / C_W_target
        p0 = beta / C_W_target                      # beta = C_W p_c / h0
        load = {"p0": p0} if control == "pressure" else {"q0": p0 * eps_f}   # q0 = p_c eps_f h0^2/mu_f
        scaled = PhysicalCase(h0=1.0, b0=b0, l=l, nu=nu, rho_f=Wo ** 2, mu_f=1.0, omega=1.0,
                              rho_s=rho_s, G=G, **load)
        case = cls(scaled=scaled, label=label)
        want = Dimensionless(Wo=Wo, gamma=gamma, beta=beta, nu=nu, eps_f=eps_f, eps_s=eps_s,
                             control=control)
        _check_same_groups(want, case.groups)
        return case

    @classmethod
    def from_metadata(cls, meta: dict) -> "Case":
        """Inverse of `metadata()` (run.json of a run directory, for --resume)."""
        try:
            scaled = PhysicalCase(**meta["scaled"])
            physical = PhysicalCase(**meta["physical"]) if meta.get("physical") else None
        except (KeyError, TypeError) as exc:
            raise InputError(f"case metadata is incomplete or malformed ({exc})") from None
        return cls(scaled=scaled, physical=physical, label=meta.get("label", ""))

    # ------------------------------------------------------------------ derived quantities
    @property
    def rho_f(self) -> float:
        return self.scaled.rho_f

    @property
    def rho_s(self) -> float:
        return self.scaled.rho_s

    @property
    def mu_f(self) -> float:
        return 1.0

    @property
    def h0(self) -> float:
        return 1.0

    @property
    def b0(self) -> float:
        return self.scaled.b0

    @property
    def length(self) -> float:
        return self.scaled.l

    @property
    def p0(self) -> float:
        """The pressure scale p_c: p0 under pressure control, mu_f q0/(eps_f h0^2) under flow control."""
        return self.scaled.pressure_scale

    @property
    def control(self) -> str:
        return self.groups.control

    @property
    def q0(self):
        """The imposed inlet flow-rate amplitude (flow control; None under pressure control)."""
        return self.scaled.q0

    @property
    def mu_s(self) -> float:
        return self.scaled.shear_modulus

    @property
    def lambda_s(self) -> float:
        return self.scaled.lame_lambda

    @property
    def K_s(self) -> float:
        return self.scaled.bulk_modulus

    @property
    def inv_lambda_s(self) -> float:
        """1/lambda_s (0 at nu = 0.5): the mixed SVK solid's constraint."""
        return self.scaled.inverse_lame_lambda

    @property
    def inv_K_s(self) -> float:
        """1/K_s (0 at nu = 0.5): the mixed neo-Hookean solid's constraint."""
        return self.scaled.inverse_bulk_modulus

    @property
    def nu(self) -> float:
        return self.scaled.nu

    @property
    def incompressible(self) -> bool:
        """nu = 0.5: a device without the theory's groups (module docstring)."""
        return self.scaled.nu == NU_HALF

    @property
    def beta(self) -> float:
        return self.groups.beta

    @property
    def period(self) -> float:
        return 2 * math.pi

    @property
    def output_scales(self) -> dict:
        """The scales of the reduced outputs in scaled units (the one place): P = p/p0 (p0 = p_c),
        U = u/(beta h0), Q = q l mu_f/(p0 h0^3)."""
        return {"P": self.p0, "U": self.beta * self.h0,
                "Q": self.p0 * self.h0 ** 3 / (self.length * self.mu_f)}

    @property
    def si_units(self) -> "SIUnits":
        """SI values of the scaled units: of the dimensional case when there is one, else of the
        paper's (h0 = 45 um, mu_f = 0.12 Pa s, omega = 17951.94 rad/s; `assumed` is then True).
        Used where the published scripts work in SI: mshr meshes in metres, absolute tolerances."""
        pc = self.physical
        if pc is None:
            return SIUnits(length=PAPER.h0, stress=PAPER.mu_f * PAPER.omega,
                           velocity=PAPER.h0 * PAPER.omega, viscosity=PAPER.mu_f, assumed=True)
        return SIUnits(length=pc.h0, stress=pc.mu_f * pc.omega, velocity=pc.h0 * pc.omega,
                       viscosity=pc.mu_f, assumed=False)

    def metadata(self) -> dict:
        out = {"label": self.label, "scaled": self.scaled.as_dict(),
               "dimensionless": self.groups.as_dict(),
               "uz_shear": self.groups.uz_shear, "uz_grad": self.groups.uz_grad,
               "lambda_s": self.lambda_s, "K_s": self.K_s,
               "density_ratio_rho_s_over_rho_f": self.rho_s / self.rho_f}
        if self.physical is not None:
            out["physical"] = self.physical.as_dict()
        if self.incompressible:          # JSON without Infinity/NaN; the scale the outputs use
            out["lambda_s"] = out["K_s"] = out["uz_shear"] = out["uz_grad"] = None
            out["dimensionless"] = {k: (None if isinstance(v, float) and math.isnan(v) else v)
                                    for k, v in out["dimensionless"].items()}
            out["compliance_scale"] = "b0/G (nu = 0.5: C_W = 0)"
            out["theory"] = INCOMPRESSIBLE_NOTE
        return out


@dataclass(frozen=True)
class SIUnits:
    """The scaled units in SI: length [m], stress [Pa], velocity [m/s], viscosity [Pa s]."""
    length: float
    stress: float
    velocity: float
    viscosity: float
    assumed: bool = False       # True: the paper's units stand in for a case given by its groups

    @property
    def residual(self) -> float:
        """SI value [N/m, per unit width] of one unit of a momentum residual entry (stress x length)."""
        return self.stress * self.length


def _check_same_groups(a: Dimensionless, b: Dimensionless, rtol: float = 1e-9) -> None:
    for name in ("Wo", "gamma", "beta", "nu", "eps_f", "eps_s"):
        x, y = getattr(a, name), getattr(b, name)
        if abs(x - y) > rtol * max(abs(x), abs(y), 1e-300):
            raise RuntimeError(f"scaled case does not reproduce {name}: wanted {x!r}, got {y!r}")
