"""Primary (O(1)) flow: kappa, P0a, Q0a, UY0a, UZ0a, VZ0a, VY0a; the tension appendix.

Pressure control (eq:Pa0_soln):  P0a = sinh(kappa(1-Z))/sinh(kappa),
    kappa = sqrt(i gamma/(f0 + i gamma (theta - vartheta f1)))     (variant='paper', default),
    kappa = sqrt(i gamma/(f0 + i gamma theta))                     (variant='published-script', see variants.py).
Flow-rate control (eq:Pa0_soln_q_control):  P0a = sinh(kappa(1-Z))/(f0 kappa cosh kappa).
Displacements (eq:Ua0_soln):  UY0a = (f0/(i gamma)) P0a'',  UZ0a = (eps_s h0/(C_W G) f1 - eps_s vartheta_hat) P0a'.
Tension-regularised clamped solution, Appendix C (eq:P0a_soln_CV_clamped, eq:U0a_soln_CV_clamped, eq:a11).

UY0a = (f0/(i gamma)) P0a'' under both variants (= P0a - theta P0a'' for the script's kappa).
All parameters broadcast (numpy arrays of Wo, gamma, theta, vartheta); Z is the last axis.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from . import womersley
from .params import check_nonnegative, check_positive
from .variants import check_variant, foundation_coefficient

__all__ = ["kappa", "PrimaryProfile", "PrimaryResult", "primary", "hyp_ratio", "int_P0conj_dP0",
           "int_P_conj_dP"]


def _check_control(control: str) -> None:
    if control not in ("pressure", "flow"):
        raise ValueError(f"control must be 'pressure' or 'flow' (got {control!r})")


def hyp_ratio(lam, w, num: str, den: str):
    """num(lam w)/den(lam) for num, den in {'sinh','cosh'}, w in [0,1], without overflow.

    Uses the root with Re(lam) >= 0 (parity restored), e^{lam(w-1)} (1 -/+ e^{-2 lam w})/(1 -/+ e^{-2 lam}),
    with expm1 for the sinh factors so that small |lam| keeps full precision.
    """
    lam = np.asarray(lam, dtype=complex)
    flip = lam.real < 0
    lam_p = np.where(flip, -lam, lam)
    lw = lam_p[..., None] * w if np.ndim(w) else lam_p * w
    lp = lam_p[..., None] if np.ndim(w) else lam_p
    top = -np.expm1(-2 * lw) if num == "sinh" else 1 + np.exp(-2 * lw)
    bot = -np.expm1(-2 * lp) if den == "sinh" else 1 + np.exp(-2 * lp)
    r = np.exp(lw - lp) * top / bot
    if (num == "sinh") != (den == "sinh"):            # odd ratio: sign flips with lam
        sign = np.where(flip, -1.0, 1.0)
        r = r * (sign[..., None] if np.ndim(w) else sign)
    return r


def kappa(Wo, gamma, theta, vartheta, variant: str = "paper"):
    """Complex wavenumber kappa (eq:Pa0_soln), principal root (Re kappa >= 0).

    variant='published-script' drops the vartheta f1 term (kappa = sqrt(i gamma/(f0 + i gamma theta))).
    """
    check_variant(variant)
    check_positive("gamma", gamma)
    check_nonnegative("theta", theta)
    check_nonnegative("vartheta", vartheta)
    F0, F1 = womersley.f0(Wo), womersley.f1(Wo)
    g = np.asarray(gamma, dtype=float)
    return np.sqrt(1j * g / (F0 + 1j * g * foundation_coefficient(theta, vartheta, F1, variant)))


@dataclass
class PrimaryProfile:
    """The primary solution as functions of Z for one set of (broadcast) parameters."""
    Wo: np.ndarray
    gamma: np.ndarray
    theta: np.ndarray
    vartheta: np.ndarray
    control: str
    tension: float
    f0: np.ndarray
    f1: np.ndarray
    kappa: np.ndarray
    lam1: np.ndarray
    lam2: Optional[np.ndarray]      # None without tension
    a11: np.ndarray
    variant: str = "paper"

    @property
    def rate_max(self) -> float:
        """Largest |exponential rate| in Z (sets the Z quadrature)."""
        r = np.abs(self.lam1)
        if self.lam2 is not None:
            r = np.maximum(r, np.abs(self.lam2))
        return float(np.max(r))

    # --- pressure and its derivatives ------------------------------------------------------
    def _terms(self, Z, order: int):
        w = 1.0 - np.asarray(Z, dtype=float)
        if self.lam2 is None:
            lam = self.lam1[..., None]
            if self.control == "pressure":           # sinh(k w)/sinh k
                base = {0: hyp_ratio(self.lam1, w, "sinh", "sinh"),
                        1: -lam * hyp_ratio(self.lam1, w, "cosh", "sinh")}
            else:                                     # sinh(k w)/(f0 k cosh k)
                c = 1.0 / (self.f0 * self.lam1)[..., None]
                base = {0: c * hyp_ratio(self.lam1, w, "sinh", "cosh"),
                        1: -c * lam * hyp_ratio(self.lam1, w, "cosh", "cosh")}
            if order == 2:
                return lam ** 2 * base[0]
            return base[order]
        l1, l2 = self.lam1[..., None], self.lam2[..., None]
        a = self.a11[..., None]
        r = (l1 / l2) ** 2
        s1, s2 = hyp_ratio(self.lam1, w, "sinh", "sinh"), hyp_ratio(self.lam2, w, "sinh", "sinh")
        if order == 0:
            return a * (s1 - r * s2)
        if order == 1:
            c1, c2 = hyp_ratio(self.lam1, w, "cosh", "sinh"), hyp_ratio(self.lam2, w, "cosh", "sinh")
            return a * (-l1 * c1 + r * l2 * c2)
        return a * l1 ** 2 * (s1 - s2)

    def P(self, Z):
        """P0a(Z)."""
        return self._terms(Z, 0)

    def dP(self, Z):
        """dP0a/dZ."""
        return self._terms(Z, 1)

    def d2P(self, Z):
        """d^2P0a/dZ^2 (= kappa^2 P0a without tension)."""
        return self._terms(Z, 2)

    def UY(self, Z):
        """UY0a = (f0/(i gamma)) P0a''  (eq:UYa0_soln, eq:U0a_soln_CV_clamped)."""
        return (self.f0 / (1j * self.gamma))[..., None] * self.d2P(Z)

    def UZ(self, Z, uz_shear, uz_grad):
        """UZ0a = (eps_s h0/(C_W G) f1 - eps_s vartheta_hat) P0a'  (eq:UZa0_soln)."""
        return (np.asarray(uz_shear) * self.f1 - np.asarray(uz_grad))[..., None] * self.dP(Z)

    def Q(self, Z):
        """Q0a = f0 (-dP0a/dZ)  (eq:Qa0_soln)."""
        return -self.f0[..., None] * self.dP(Z)

    def VZ(self, Y, Z):
        """VZ0a(Y, Z) = phi(Y) (-P0a'(Z)) (eq:Vza0_soln); shape (..., nY, nZ)."""
        phi, _, _ = womersley.profiles(self.Wo, Y)
        return phi[..., :, None] * (-self.dP(Z))[..., None, :]

    def VY(self, Y, Z):
        """VY0a(Y, Z) = Phi(Y) P0a''(Z): continuity with VY0a(0) = 0; shape (..., nY, nZ)."""
        _, _, Phi = womersley.profiles(self.Wo, Y)
        return Phi[..., :, None] * self.d2P(Z)[..., None, :]


def _tension_roots(f0, b, gamma, T):
    """Roots x = lambda^2 of T f0 x^2 - b x + i gamma = 0: (small, large), cancellation-free."""
    disc = np.sqrt(b * b - 4.0 * T * f0 * 1j * gamma)
    sgn = np.where(np.real(np.conj(b) * disc) >= 0, 1.0, -1.0)
    q = b + sgn * disc
    return 2j * gamma / q, q / (2.0 * T * f0)


def primary_profile(Wo, gamma, theta, vartheta, control: str = "pressure", tension: float = 0.0,
                    variant: str = "paper"):
    """Build the PrimaryProfile (validated, broadcast); `variant` as in kappa (also in the tension roots)."""
    _check_control(control)
    check_variant(variant)
    check_positive("Wo", Wo)
    check_positive("gamma", gamma)
    check_nonnegative("theta", theta)
    check_nonnegative("vartheta", vartheta)
    check_nonnegative("tension", tension)
    Wo, gamma, theta, vartheta = np.broadcast_arrays(*(np.asarray(x, dtype=float)
                                                       for x in (Wo, gamma, theta, vartheta)))
    F0, F1 = womersley.f0(Wo), womersley.f1(Wo)
    coef = foundation_coefficient(theta, vartheta, F1, variant)
    k = np.sqrt(1j * gamma / (F0 + 1j * gamma * coef))
    if tension == 0.0:
        return PrimaryProfile(Wo, gamma, theta, vartheta, control, 0.0, F0, F1, k, k, None,
                              np.ones_like(k), variant)
    b = 1j * gamma * coef + F0
    x1, x2 = _tension_roots(F0, b, gamma, tension)
    l1, l2 = np.sqrt(x1), np.sqrt(x2)
    if control == "pressure":
        a11 = l2 ** 2 / (l2 ** 2 - l1 ** 2)                                      # eq:a11
    else:
        coth1 = hyp_ratio(l1, 1.0, "cosh", "sinh")
        coth2 = hyp_ratio(l2, 1.0, "cosh", "sinh")
        a11 = (1.0 / F0) * l2 ** 2 / (l2 ** 2 * l1 * coth1 - l1 ** 2 * l2 * coth2)
    return PrimaryProfile(Wo, gamma, theta, vartheta, control, float(tension), F0, F1, k, l1, l2, a11,
                          variant)


@dataclass
class PrimaryResult:
    """Primary phasors sampled on Z (complex arrays, Z last)."""
    kappa: np.ndarray
    f0: np.ndarray
    f1: np.ndarray
    Z: np.ndarray
    P0a: np.ndarray
    dP0a: np.ndarray
    UY0a: np.ndarray
    UZ0a: Optional[np.ndarray]   # None unless uz_shear and uz_grad were given
    Q0a: np.ndarray
    profile: PrimaryProfile


def default_Z(Z=None, nz: int = 201) -> np.ndarray:
    if Z is None:
        if nz < 2:
            raise ValueError(f"nz must be >= 2 (got {nz})")
        return np.linspace(0.0, 1.0, nz)
    Z = np.asarray(Z, dtype=float)
    if Z.ndim != 1 or np.any(Z < 0) or np.any(Z > 1) or np.any(np.diff(Z) <= 0):
        raise ValueError("Z must be a strictly increasing 1-D array inside [0, 1]")
    return Z


def primary(Wo, gamma, theta, vartheta, *, control: str = "pressure", Z=None, nz: int = 201,
            uz_shear=None, uz_grad=None, tension: float = 0.0, variant: str = "paper") -> PrimaryResult:
    """Primary phasors P0a, UY0a, UZ0a, Q0a on Z (eq:Pa0_soln / eq:Pa0_soln_q_control, eq:Ua0_soln).

    uz_shear = eps_s h0/(C_W G) and uz_grad = eps_s vartheta_hat (see params.Dimensionless) are needed
    for UZ0a only.  tension > 0 gives Appendix C's clamped solution.  variant='published-script' uses the
    script's kappa (no vartheta f1 term); UZ0a keeps eq:UZa0_soln under both variants.
    """
    Z = default_Z(Z, nz)
    pr = primary_profile(Wo, gamma, theta, vartheta, control, tension, variant)
    UZ = None
    if uz_shear is not None and uz_grad is not None:
        UZ = pr.UZ(Z, uz_shear, uz_grad)
    return PrimaryResult(kappa=pr.kappa, f0=pr.f0, f1=pr.f1, Z=Z, P0a=pr.P(Z), dP0a=pr.dP(Z),
                         UY0a=pr.UY(Z), UZ0a=UZ, Q0a=pr.Q(Z), profile=pr)


def int_P0conj_dP0(kappa_, Z):
    """The paper's closed form of int_0^Z conj(P0a) dP0a/dZ dZ, pressure control (eq:int_P0as_dP0aDz).

    Written as printed (overflows for Re kappa > ~350); used to check int_P_conj_dP."""
    k = np.asarray(kappa_, dtype=complex)[..., None]
    kr, ki = k.real, k.imag
    Z = np.asarray(Z, dtype=float)
    w = 1.0 - Z
    abs_sinh2 = np.abs(np.sinh(k)) ** 2
    term_r = (np.cosh(2 * kr) - np.cosh(2 * w * kr)) / kr
    term_i = 1j * (np.cos(2 * ki) - np.cos(2 * w * ki)) / ki
    return -0.25 * k / abs_sinh2 * (term_r + term_i)


def int_P_conj_dP(pr: "PrimaryProfile", Z):
    """K(Z) = int_0^Z P0a conj(P0a') dZ in closed form, overflow- and cancellation-free.

    For P0a = A sinh(kappa w), w = 1 - Z (A = 1/sinh kappa, or 1/(f0 kappa cosh kappa) under flow control):
        K = -conj(kappa)/2 |A|^2 [ sinh(kr(1+w)) sinh(kr(1-w))/kr + i sin(ki(1+w)) sin(ki(1-w))/ki ],
    the conjugate of eq:int_P0as_dP0aDz.  Both terms are scaled by e^{-2 kr}:
        e^{2kr} sinh(kr(1+w)) sinh(kr(1-w)) / 4 ... = expm1(-2kr(1+w)) expm1(-2kr(1-w))/4,
        e^{-2kr}|sinh k|^2 = (expm1(-2kr)/2)^2 + e^{-2kr} sin^2 ki   (|sinh k|^2 = sinh^2 kr + sin^2 ki),
        e^{-2kr}|cosh k|^2 = (expm1(-2kr)/2)^2 + e^{-2kr} cos^2 ki.
    """
    if pr.lam2 is not None:
        raise ValueError("int_P_conj_dP: closed form only without tension")
    k = np.asarray(pr.kappa, dtype=complex)
    k = np.where(k.real < 0, -k, k)[..., None]        # K is even in kappa
    kr = np.maximum(k.real, 1e-300)
    ki = np.where(k.imag == 0, 1e-300, k.imag)
    w = 1.0 - np.asarray(Z, dtype=float)
    e2 = np.exp(-2 * kr)
    trig = np.sin(ki) ** 2 if pr.control == "pressure" else np.cos(ki) ** 2
    D = (np.expm1(-2 * kr) / 2) ** 2 + e2 * trig                      # e^{-2kr} |sinh or cosh|^2
    if pr.control == "flow":
        D = D * np.abs(pr.f0[..., None] * k) ** 2
    R = np.expm1(-2 * kr * (1 + w)) * np.expm1(-2 * kr * (1 - w)) / (4 * kr)
    I = e2 * np.sin(ki * (1 + w)) * np.sin(ki * (1 - w)) / ki
    return -np.conj(k) / 2 * (R + 1j * I) / D
