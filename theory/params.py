"""Physical <-> dimensionless parameters: the only place C_W, C_I, C_H, theta and vartheta are computed.

Notation follows the paper (Table I and Sec. II):
    C_W = (1-2nu)/(2(1-nu)) b0/G          Winkler compliance
    C_I = 2nu(nu-1/4)/(3(1-nu)^2) b0/G     incompressible-foundation compliance
    C_H = (nu-1/4)/(1-nu) b0/G             horizontal-displacement compliance
    Wo = h0 sqrt(rho_f omega/mu_f),  gamma = C_W l^2 mu_f omega/h0^3,  beta = C_W p_c/h0,
    eps_f = h0/l, eps_s = b0/l, theta = eps_s^2 C_I/C_W, vartheta = eps_f eps_s C_H/C_W.
Pressure control: p_c = p0.  Flow-rate control (Appendix B): p_c = mu_f q0/(eps_f h0^2).

An incompressible layer (nu = 1/2) is a device, not a set of the paper's groups: C_W = 0 there, so
gamma = beta = 0 and theta = eps_s^2 C_I/C_W is infinite (the foundation model's Winkler term, the
one its scalings rest on, vanishes; its nu -> 1/2 limit is a rigid channel at leading order).  A
PhysicalCase takes nu = 1/2 (the FEM's mixed solid needs only 1/K = 0); its `compliance_scale`
there is the shear compliance b0/G (C_W = (1 - 2nu) b0/(2(1 - nu)G): the factor besides
(1 - 2nu)), so gamma, beta and U = u/(beta h0) stay finite, on that scale; the theory's own groups
(theta, vartheta, ...) are NaN and every theory entry point refuses them (INCOMPRESSIBLE_NOTE).
"""
from __future__ import annotations

import math
from dataclasses import InitVar, asdict, dataclass, field
from typing import Optional

import numpy as np

__all__ = [
    "compliances", "foundation_hats", "Dimensionless", "PhysicalCase", "paper_physical",
    "paper_length", "paper_eps", "check_positive", "check_poisson", "PAPER", "flux_uL_per_min_per_mm",
    "UL_PER_MIN_PER_MM", "ParameterError", "compliance_scale", "INCOMPRESSIBLE_NOTE", "NU_HALF",
]

NU_HALF = 0.5
INCOMPRESSIBLE_NOTE = ("the theory is not defined at nu = 0.5: the combined foundation model's "
                       "Winkler compliance C_W = (1 - 2 nu)/(2 (1 - nu)) b0/G vanishes, so gamma = "
                       "beta = 0 and theta = eps_s^2 C_I/C_W is infinite (its nu -> 1/2 limit is a "
                       "rigid channel at leading order, while the layer's deflection comes from what "
                       "the model drops); the FEM's mixed solid takes nu = 0.5 (docs/solid.md)")


class ParameterError(ValueError):
    """A parameter outside its physical range (the message names it): a user's input, not a bug."""


# --------------------------------------------------------------------------- validation
def check_positive(name: str, value) -> None:
    """Raise ParameterError naming `name` unless every entry of `value` is finite and > 0."""
    arr = np.asarray(value, dtype=float)
    if arr.size == 0 or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ParameterError(f"{name} must be finite and > 0 (got {value!r})")


def check_poisson(nu, incompressible: bool = False) -> None:
    """nu in [0, 0.5), or [0, 0.5] with incompressible=True (a device: the FEM takes nu = 0.5, the
    theory's groups do not, INCOMPRESSIBLE_NOTE)."""
    arr = np.asarray(nu, dtype=float)
    if not np.all(np.isfinite(arr)) or np.any(arr < 0) or np.any(arr > NU_HALF):
        raise ParameterError(f"nu (Poisson ratio) must lie in [0, 0.5] (got {nu!r})")
    if not incompressible and np.any(arr == NU_HALF):
        raise ParameterError(f"nu = 0.5 is refused here: {INCOMPRESSIBLE_NOTE}")


def check_aspect(name: str, value) -> None:
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0) or np.any(arr >= 1):
        raise ParameterError(f"{name} (aspect ratio) must lie in (0, 1) (got {value!r})")


def check_nonnegative(name: str, value) -> None:
    arr = np.asarray(value, dtype=float)
    if name in ("theta", "vartheta") and np.any(np.isnan(arr)):
        # the foundation coefficients of a device at nu = 0.5 (Dimensionless.incompressible)
        raise ParameterError(f"{name} is NaN: {INCOMPRESSIBLE_NOTE}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ParameterError(f"{name} must be finite and >= 0 (got {value!r})")


# --------------------------------------------------------------------------- material laws
def compliances(nu: float, b0: float, G: float) -> tuple[float, float, float]:
    """(C_W, C_I, C_H) of the combined foundation model [Chandler & Vella 2020; Table I caption]
    (finite at nu = 0.5, where C_W = 0)."""
    check_poisson(nu, incompressible=True)
    check_positive("b0", b0)
    check_positive("G", G)
    s = b0 / G
    C_W = (1 - 2 * nu) / (2 * (1 - nu)) * s
    C_I = 2 * nu * (nu - 0.25) / (3 * (1 - nu) ** 2) * s
    C_H = (nu - 0.25) / (1 - nu) * s
    return C_W, C_I, C_H


def compliance_scale(nu: float, b0: float, G: float) -> float:
    """The compliance of the displacement scale u_c = C p_c: C_W (the paper's) for nu < 0.5, the
    shear compliance b0/G at nu = 0.5, where C_W = 0 (module docstring)."""
    if nu == NU_HALF:
        check_positive("b0", b0)
        check_positive("G", G)
        return b0 / G
    return compliances(nu, b0, G)[0]


def foundation_hats(nu: float) -> tuple[float, float]:
    """(theta_hat, vartheta_hat) = (C_I/C_W, C_H/C_W): functions of nu only (singular at 0.5)."""
    check_poisson(nu)
    theta_hat = 4 * nu * (nu - 0.25) / (3 * (1 - nu) * (1 - 2 * nu))
    vartheta_hat = 2 * (nu - 0.25) / (1 - 2 * nu)
    return theta_hat, vartheta_hat


def shear_modulus(E: float, nu: float) -> float:
    return E / (2.0 * (1.0 + nu))


# --------------------------------------------------------------------------- dimensionless set
@dataclass(frozen=True)
class Dimensionless:
    """The dimensionless groups of one case (Table I), plus the foundation coefficients.

    `h0_over_CWG` = h0/(C_W G) multiplies eps_s f1 in U_Z (eq:UZa0_soln).
    nu = 0.5 only for a device (PhysicalCase.dimensionless, incompressible_device=True): gamma and
    beta on the compliance scale b0/G (compliance_scale), the foundation coefficients NaN: the
    theory is not defined there (`incompressible`, INCOMPRESSIBLE_NOTE).
    """
    Wo: float
    gamma: float
    beta: float
    nu: float
    eps_f: float
    eps_s: float
    control: str = "pressure"
    theta_hat: float = field(init=False)
    vartheta_hat: float = field(init=False)
    theta: float = field(init=False)
    vartheta: float = field(init=False)
    h0_over_CWG: float = field(init=False)
    incompressible_device: InitVar[bool] = False

    def __post_init__(self, incompressible_device):
        check_positive("Wo", self.Wo)
        check_positive("gamma", self.gamma)
        check_positive("beta", self.beta)
        check_poisson(self.nu, incompressible=incompressible_device)
        check_aspect("eps_f", self.eps_f)
        check_aspect("eps_s", self.eps_s)
        if self.control not in ("pressure", "flow"):
            raise ParameterError(f"control must be 'pressure' or 'flow' (got {self.control!r})")
        if self.incompressible:                  # no foundation model (INCOMPRESSIBLE_NOTE)
            for name in ("theta_hat", "vartheta_hat", "theta", "vartheta", "h0_over_CWG"):
                object.__setattr__(self, name, math.nan)
            return
        th, vth = foundation_hats(self.nu)
        # C_W G / b0 = (1-2nu)/(2(1-nu))  =>  h0/(C_W G) = (h0/b0) 2(1-nu)/(1-2nu)
        h0_b0 = self.eps_f / self.eps_s
        object.__setattr__(self, "theta_hat", th)
        object.__setattr__(self, "vartheta_hat", vth)
        object.__setattr__(self, "theta", self.eps_s ** 2 * th)
        object.__setattr__(self, "vartheta", self.eps_f * self.eps_s * vth)
        object.__setattr__(self, "h0_over_CWG", h0_b0 * 2 * (1 - self.nu) / (1 - 2 * self.nu))

    @property
    def incompressible(self) -> bool:
        """nu = 0.5: the groups of a device on the compliance scale b0/G, no theory."""
        return self.nu == NU_HALF

    def require_theory(self) -> None:
        """ParameterError (INCOMPRESSIBLE_NOTE) when the theory is not defined for these groups."""
        if self.incompressible:
            raise ParameterError(INCOMPRESSIBLE_NOTE)

    @property
    def uz_shear(self) -> float:
        """eps_s h0/(C_W G): coefficient of the wall shear stress in U_Z."""
        return self.eps_s * self.h0_over_CWG

    @property
    def uz_grad(self) -> float:
        """eps_s vartheta_hat: coefficient of dP/dZ in U_Z."""
        return self.eps_s * self.vartheta_hat

    def as_dict(self) -> dict:
        return asdict(self)


# --------------------------------------------------------------------------- physical set
@dataclass(frozen=True)
class PhysicalCase:
    """Dimensional inputs (SI). Give exactly one of E, G and exactly one of p0, q0.  nu = 0.5 (an
    incompressible layer) is a device the FEM can take (module docstring)."""
    h0: float
    b0: float
    l: float
    nu: float
    rho_f: float
    mu_f: float
    omega: float
    rho_s: float = 1000.0
    E: Optional[float] = None
    G: Optional[float] = None
    p0: Optional[float] = None
    q0: Optional[float] = None

    def __post_init__(self):
        for name in ("h0", "b0", "l", "rho_f", "mu_f", "omega", "rho_s"):
            check_positive(name, getattr(self, name))
        check_poisson(self.nu, incompressible=True)
        if (self.E is None) == (self.G is None):
            raise ParameterError("give exactly one of E (Young's modulus) and G (shear modulus)")
        if (self.p0 is None) == (self.q0 is None):
            raise ParameterError("give exactly one of p0 (pressure amplitude) and q0 (flow-rate amplitude)")
        for name in ("E", "G", "p0", "q0"):
            v = getattr(self, name)
            if v is not None:
                check_positive(name, v)
        check_aspect("eps_f = h0/l", self.h0 / self.l)
        check_aspect("eps_s = b0/l", self.b0 / self.l)

    @property
    def shear_modulus(self) -> float:
        return self.G if self.G is not None else shear_modulus(self.E, self.nu)

    @property
    def youngs_modulus(self) -> float:
        return self.E if self.E is not None else 2 * self.G * (1 + self.nu)

    @property
    def lame_lambda(self) -> float:
        """lambda_s = 2 G nu/(1-2nu) (inf at nu = 0.5)."""
        if self.nu == NU_HALF:
            return math.inf
        return 2 * self.shear_modulus * self.nu / (1 - 2 * self.nu)

    @property
    def bulk_modulus(self) -> float:
        """K = lambda_s + 2 mu_s/3 (plane-strain neo-Hookean of eq:2nd piola stress; inf at 0.5)."""
        return self.lame_lambda + 2 * self.shear_modulus / 3

    @property
    def inverse_lame_lambda(self) -> float:
        """1/lambda_s = (1-2nu)/(2 G nu): 0 at nu = 0.5, inf at nu = 0 (the mixed SVK's constraint)."""
        return math.inf if self.nu == 0 else (1 - 2 * self.nu) / (2 * self.shear_modulus * self.nu)

    @property
    def inverse_bulk_modulus(self) -> float:
        """1/K = 3(1-2nu)/(2 G (1+nu)): 0 at nu = 0.5 (the mixed neo-Hookean's constraint)."""
        return 3 * (1 - 2 * self.nu) / (2 * self.shear_modulus * (1 + self.nu))

    @property
    def control(self) -> str:
        return "pressure" if self.p0 is not None else "flow"

    @property
    def C_W(self) -> float:
        return compliances(self.nu, self.b0, self.shear_modulus)[0]

    @property
    def compliance(self) -> float:
        """The compliance of the displacement scale: C_W, or b0/G at nu = 0.5 (compliance_scale)."""
        return compliance_scale(self.nu, self.b0, self.shear_modulus)

    @property
    def pressure_scale(self) -> float:
        """p_c: p0 under pressure control, mu_f q0/(eps_f h0^2) under flow control."""
        if self.p0 is not None:
            return self.p0
        return self.mu_f * self.q0 / ((self.h0 / self.l) * self.h0 ** 2)

    @property
    def displacement_scale(self) -> float:
        """u_c = beta h0 = C_W p_c [m]: U = u/u_c (Table I); b0 p_c/G at nu = 0.5."""
        return self.compliance * self.pressure_scale

    @property
    def velocity_scale(self) -> float:
        """v_c = h0^2 p_c/(mu_f l) [m/s]: V_Z = v_z/v_c (eq:ndvars)."""
        return self.h0 ** 2 * self.pressure_scale / (self.mu_f * self.l)

    @property
    def flux_scale(self) -> float:
        """q_c = v_c h0 = p_c h0^3/(mu_f l) [m^2/s per unit width]: Q = q/q_c."""
        return self.velocity_scale * self.h0

    def dimensionless(self) -> Dimensionless:
        """The groups (Table I); at nu = 0.5 on the compliance scale b0/G, without the theory's."""
        C = self.compliance
        return Dimensionless(
            Wo=self.h0 * math.sqrt(self.rho_f * self.omega / self.mu_f),
            gamma=C * self.l ** 2 * self.mu_f * self.omega / self.h0 ** 3,
            beta=C * self.pressure_scale / self.h0,
            nu=self.nu,
            eps_f=self.h0 / self.l,
            eps_s=self.b0 / self.l,
            control=self.control,
            incompressible_device=self.nu == NU_HALF,
        )

    def as_dict(self) -> dict:
        return asdict(self)


# --------------------------------------------------------------------------- units
UL_PER_MIN_PER_MM = 1e-3 * 1e9 * 60.0     # (m^2/s per unit width) x 1 mm -> uL/min


def flux_uL_per_min_per_mm(q):
    """A flux per unit width q [m^2/s] as uL/min per mm of channel width."""
    return np.asarray(q, dtype=float) * UL_PER_MIN_PER_MM if np.ndim(q) else float(q) * UL_PER_MIN_PER_MM


# --------------------------------------------------------------------------- the paper's cases
@dataclass(frozen=True)
class _Paper:
    """Dimensional values of the published runs (issue 3; data set RPC25_PURR)."""
    h0: float = 45e-6
    b0: float = 45e-6
    E: float = 0.59e6
    nu: float = 0.45
    rho_s: float = 1000.0
    mu_f: float = 0.12
    rho_f_per_Wo2: float = 3301.0      # rho_f = 3301 Wo^2 kg/m^3
    omega: float = 17951.94
    p0: float = 7584.3
    lengths: tuple = ((0.5, 1.0256e-3), (1.0, 1.4504e-3), (1.5, 1.7763e-3))


PAPER = _Paper()


def paper_length(gamma: float) -> float:
    """Channel length l of the paper for elastoviscous number gamma (l proportional to sqrt(gamma))."""
    check_positive("gamma", gamma)
    for g, l in PAPER.lengths:
        if abs(gamma - g) < 1e-12:
            return l
    return PAPER.lengths[1][1] * math.sqrt(gamma)


def paper_physical(Wo: float, gamma: float) -> PhysicalCase:
    """The dimensional case the paper simulated for (Wo, gamma)."""
    check_positive("Wo", Wo)
    return PhysicalCase(h0=PAPER.h0, b0=PAPER.b0, l=paper_length(gamma), nu=PAPER.nu,
                        rho_f=PAPER.rho_f_per_Wo2 * Wo ** 2, mu_f=PAPER.mu_f, omega=PAPER.omega,
                        rho_s=PAPER.rho_s, E=PAPER.E, p0=PAPER.p0)


def paper_eps(gamma) -> np.ndarray:
    """eps_f = eps_s = h0/l of the paper's choice of varying gamma through l (~0.0310/sqrt(gamma))."""
    check_positive("gamma", gamma)
    g = np.asarray(gamma, dtype=float)
    return PAPER.h0 / np.vectorize(paper_length, otypes=[float])(g)


def paper_foundation(gamma, nu: float = PAPER.nu) -> tuple[np.ndarray, np.ndarray]:
    """(theta, vartheta) for the paper's geometry at elastoviscous number gamma."""
    eps = paper_eps(gamma)
    th, vth = foundation_hats(nu)
    return eps ** 2 * th, eps ** 2 * vth
