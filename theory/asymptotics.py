"""Asymptotic forms: kappa for small/large Wo, Wo_c (eq:Wor_c), limits of <Q1> (Appendix A)."""
from __future__ import annotations

import numpy as np

from . import womersley
from .params import check_nonnegative, check_positive

__all__ = ["kappa_small_Wo", "kappa_large_Wo", "Wo_c", "Q1_gamma0", "Q1_gamma0_approx", "Q1_Wo0",
           "Q1_Wo4_coefficient", "COEF_WO4_APPROX"]

COEF_WO4_APPROX = 31.0 / 2100.0     # the paper's coefficient, derived from eq:combined_approx
I32 = np.exp(1j * 3 * np.pi / 4)


def kappa_small_Wo(Wo, gamma, theta, vartheta):
    """kappa ~ 2 sqrt(3 i g/(6 i g (2th+vth) + 1)) {1 + (1 + 5 i g vth)/20 [i g/(6 i g(2th+vth)+1)] Wo^2}, Wo -> 0."""
    Wo, g, th, vth = (np.asarray(x, dtype=float) for x in (Wo, gamma, theta, vartheta))
    D = 6j * g * (2 * th + vth) + 1
    return 2 * np.sqrt(3j * g / D) * (1 + (1 + 5j * g * vth) / 20 * (1j * g / D) * Wo ** 2)


def kappa_large_Wo(Wo, gamma, theta, vartheta):
    """Large-Wo kappa: combined foundation (theta, vartheta != 0) or Winkler (theta = vartheta = 0)."""
    Wo, g, th, vth = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (Wo, gamma, theta, vartheta)))
    winkler = (th == 0) & (vth == 0)
    out = np.empty(Wo.shape, dtype=complex)
    w = winkler
    out[w] = np.sqrt(g[w]) * (1j * Wo[w] + np.sqrt(1j) + 1.5 / Wo[w])
    c = ~winkler
    if np.any(c & (th == 0)):
        raise ValueError("kappa_large_Wo: the combined-foundation form needs theta > 0")
    t, v, W, G = th[c], vth[c], Wo[c], g[c]
    out[c] = (1 + I32 * v / (2 * t * W) + (4 * t - 3j * G * v ** 2) / (8 * G * t ** 2 * W ** 2)) / np.sqrt(t)
    return out


def Wo_c(gamma, theta, vartheta):
    """Cut-off Womersley number (eq:Wor_c): -(vth/th)/(2 sqrt 2) + sqrt((vth/th)^2/8 + 1/(th gamma))."""
    check_positive("gamma", gamma)
    check_positive("theta", theta)
    check_nonnegative("vartheta", vartheta)
    r = np.asarray(vartheta, dtype=float) / np.asarray(theta, dtype=float)
    return -r / (2 * np.sqrt(2)) + np.sqrt(r ** 2 / 8 + 1 / (np.asarray(theta) * np.asarray(gamma)))


def Q1_gamma0(Wo):
    """gamma -> 0 limit of the exact <Q1>: P0a -> 1-Z, UY0a -> 1-Z, P0a'' -> i gamma (1-Z)/f0, so
    <Q1> = -1/2 Re[conj(f1)/4 + i Wo^2 S/(2 f0)]  (-> 1/16 as Wo -> 0)."""
    F0, F1, S = womersley.f0(Wo), womersley.f1(Wo), womersley.inertia_moment(Wo)
    return -0.5 * np.real(np.conj(F1) / 4 + 1j * np.asarray(Wo) ** 2 * S / (2 * F0))


def Q1_gamma0_approx(Wo):
    """As Q1_gamma0 with Appendix A's parabolic S = -3|v0|^2/35."""
    F0, F1, S = womersley.f0(Wo), womersley.f1(Wo), womersley.inertia_moment_approx(Wo)
    return -0.5 * np.real(np.conj(F1) / 4 + 1j * np.asarray(Wo) ** 2 * S / (2 * F0))


def Q1_Wo4_coefficient(approx: bool = False, Wo: float = 0.05) -> float:
    """c in <Q1> ~ (1 - c Wo^4)/16 as gamma -> 0, by Richardson extrapolation in Wo^4 (the expansion is in
    powers of Wo^4): c(W) = (1 - 16 Q1(W))/W^4 = c - d W^4 + ..., combined at W and W/2."""
    f = Q1_gamma0_approx if approx else Q1_gamma0
    W = np.array([Wo, Wo / 2])
    c = (1 - 16 * f(W)) / W ** 4
    return float((16 * c[1] - c[0]) / 15)


def Q1_Wo0(gamma, theta, vartheta):
    """Wo -> 0 limit, leading terms in gamma: (1/16){1 - [12(2th+vth) + 36(2th+vth)^2] gamma^2}."""
    a = 2 * np.asarray(theta) + np.asarray(vartheta)
    return (1 - (12 * a + 36 * a ** 2) * np.asarray(gamma) ** 2) / 16
