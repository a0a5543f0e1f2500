"""Oscillatory (Womersley) channel flow: f0, f1 and the axial/vertical velocity profiles.

The primary axial velocity is V_{Z,0,a}(Y,Z) = phi(Y; Wo) G(Z) with G = -dP0a/dZ (eq:Vza0_soln),
where phi solves  i Wo^2 phi = 1 + phi'',  phi(0) = phi(1) = 0.  Then
    f0 = int_0^1 phi dY           (eq:Qa0_soln),      f1 = phi'(1)      (eq:dVz0dYat1),
    Phi(Y) = int_0^Y phi dY'      (so that V_{Y,0,a} = Phi(Y) d^2P0a/dZ^2 by continuity, V_{Y,0,a}(0)=0).

Numerics. With a = i^{3/2} Wo/2 (Im a > 0) every ratio of trigonometric functions is written with
e^{2 i a t}, |e^{2iat}| <= 1 for t >= 0, so nothing overflows at large Wo (tan a -> i).  For small Wo
the closed form loses digits to cancellation (1 - cos/cos ~ Wo^2), so below WO_SERIES the profile is
summed from its power series in lambda = i Wo^2:  phi = sum lambda^n c_n(Y), c_0'' = -1, c_n'' = c_{n-1},
c_n(0) = c_n(1) = 0 (polynomials; the series converges for |lambda| < pi^2).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.polynomial import polynomial as npoly

from .params import check_positive

__all__ = ["f0", "f1", "v0", "profiles", "inertia_moment", "inertia_moment_approx", "WO_SERIES"]

WO_SERIES = 0.5          # below this Wo the power series is used (error < 1e-17 with N_SERIES terms)
N_SERIES = 14
I32 = np.exp(1j * 3 * np.pi / 4)   # i^{3/2}
I12 = np.exp(1j * np.pi / 4)       # i^{1/2}


@lru_cache(maxsize=1)
def _series_polys():
    """Coefficient arrays (ascending powers of Y) of c_n, c_n' and C_n = int_0^Y c_n."""
    c = [np.array([0.0, 0.5, -0.5])]                # c_0 = Y(1-Y)/2
    for _ in range(1, N_SERIES):
        q = npoly.polyint(c[-1], m=2)              # q'' = c_{n-1}, q(0) = q'(0) = 0
        q1 = npoly.polyval(1.0, q)
        q = npoly.polysub(q, [0.0, q1])            # subtract q(1) Y so that c_n(1) = 0
        c.append(q)
    dc = [npoly.polyder(p) for p in c]
    Ic = [npoly.polyint(p) for p in c]
    return c, dc, Ic


def _series_eval(lam, Y, polys):
    """sum_n lam^n p_n(Y) for lam of shape (...,1) and Y of shape (nY,)."""
    out = np.zeros(np.broadcast_shapes(np.shape(lam), np.shape(Y)), dtype=complex)
    lam_n = np.ones_like(lam, dtype=complex)
    for p in polys:
        out = out + lam_n * npoly.polyval(Y, p)
        lam_n = lam_n * lam
    return out


def _closed(Wo, Y):
    """phi, phi', Phi from the closed forms, written overflow-free. Wo shape (...,1), Y (nY,)."""
    a = I32 * Wo / 2.0
    iW2 = 1j * Wo ** 2
    e2 = np.exp(2j * a)                                     # |e2| < 1
    den = 1.0 + e2
    eY = np.exp(2j * a * Y)
    e1mY = np.exp(2j * a * (1.0 - Y))
    cos_ratio = (eY + e1mY) / den                           # cos(a(1-2Y))/cos(a)
    sin_ratio = (e1mY - eY) / (1j * den)                    # sin(a(1-2Y))/cos(a)
    tan_a = 1j * (1.0 - e2) / den
    phi = (1.0 - cos_ratio) / iW2
    dphi = -2.0 * a * sin_ratio / iW2
    Phi = (Y - (tan_a - sin_ratio) / (2.0 * a)) / iW2
    return phi, dphi, Phi


def profiles(Wo, Y):
    """(phi, phi', Phi) with shape broadcast(Wo[..., None], Y): the Womersley profile per unit -dP/dZ."""
    Wo = np.asarray(Wo, dtype=float)
    check_positive("Wo", Wo)
    Y = np.asarray(Y, dtype=float)
    W = Wo[..., None]
    shape = np.broadcast_shapes(W.shape, Y.shape)
    phi = np.empty(shape, complex)
    dphi = np.empty(shape, complex)
    Phi = np.empty(shape, complex)
    small = np.broadcast_to(W < WO_SERIES, shape)
    Wb = np.broadcast_to(W, shape)
    Yb = np.broadcast_to(Y, shape)
    if np.any(small):
        c, dc, Ic = _series_polys()
        lam = 1j * Wb[small] ** 2
        ys = Yb[small]
        phi[small] = _series_eval(lam, ys, c)
        dphi[small] = _series_eval(lam, ys, dc)
        Phi[small] = _series_eval(lam, ys, Ic)
    big = ~small
    if np.any(big):
        p, dp, P = _closed(Wb[big], Yb[big])
        phi[big], dphi[big], Phi[big] = p, dp, P
    return phi, dphi, Phi


def f0(Wo):
    """f0(Wo) = 1/(i Wo^2) [1 - tan(i^{3/2}Wo/2)/(i^{3/2}Wo/2)]  (eq:Qa0_soln); f0 -> 1/12 as Wo -> 0."""
    return profiles(Wo, np.array([1.0]))[2][..., 0]


def f1(Wo):
    """f1(Wo) = i^{1/2}/Wo tan(i^{3/2}Wo/2)  (eq:dVz0dYat1); f1 -> -1/2 as Wo -> 0."""
    return profiles(Wo, np.array([1.0]))[1][..., 0]


def v0(Wo):
    """Centreline velocity per unit -dP/dZ, v0 = 1/(i Wo^2)[1 - 1/cos(i^{3/2}Wo/2)] (eq:Vz0_approx)."""
    return profiles(Wo, np.array([0.5]))[0][..., 0]


# --------------------------------------------------------------------------- Y quadrature
def _gauss_panels(n_per_side: int, q: float, n_gauss: int = 16):
    """Composite Gauss-Legendre nodes/weights on [0,1], panels graded geometrically to both walls."""
    edges = 0.5 * q ** np.arange(n_per_side, -1, -1.0)          # 0.5 q^K ... 0.5
    edges = np.concatenate([[0.0], edges])
    edges = np.concatenate([edges, 1.0 - edges[-2::-1]])
    x, w = np.polynomial.legendre.leggauss(n_gauss)
    a, b = edges[:-1, None], edges[1:, None]
    Y = (0.5 * (b - a) * x + 0.5 * (a + b)).ravel()
    W = (0.5 * (b - a) * w).ravel()
    return Y, W


def y_quadrature(Wo_max: float):
    """Nodes/weights on [0,1] resolving Stokes layers of thickness ~ 1/Wo_max (graded panels)."""
    q = 0.6
    smallest = min(0.05, 0.05 / max(Wo_max, 1e-12))
    K = int(np.ceil(np.log(smallest / 0.5) / np.log(q)))
    return _gauss_panels(max(K, 2), q)


def inertia_moment(Wo):
    """S(Wo) = int_0^1 Y(1-Y)/2 [Phi conj(phi') - |phi|^2] dY.

    The advective forcing of eq:Vz1T_avg_pde separates as
        (Wo^2/gamma) <V_Y0 dV_Z0/dY + V_Z0 dV_Z0/dZ> = -(Wo^2/(2 gamma)) Re[s(Y) P0a'' conj(P0a')],
        s(Y) = Phi conj(phi') - |phi|^2,
    and for u'' = f, u(0)=u(1)=0:  int_0^1 u dY = -int_0^1 Y(1-Y)/2 f dY.  Hence
        int_0^1 Vtilde dY = (Wo^2/(2 gamma)) Re[S P0a'' conj(P0a')].
    """
    Wo = np.asarray(Wo, dtype=float)
    Yq, Wq = y_quadrature(float(np.max(Wo)))
    phi, dphi, Phi = profiles(Wo, Yq)
    s = Phi * np.conj(dphi) - np.abs(phi) ** 2
    return np.sum(s * (Wq * Yq * (1 - Yq) / 2), axis=-1)


def forcing_shape(Wo, Y):
    """s(Y) = Phi conj(phi') - |phi|^2 (see inertia_moment), for the BVP method."""
    phi, dphi, Phi = profiles(Wo, Y)
    return Phi * np.conj(dphi) - np.abs(phi) ** 2


def inertia_moment_approx(Wo):
    """S of the parabolic approximation of Appendix A: S = -3 |v0|^2/35 (eq:int_til_Vz1_approx)."""
    return -3.0 * np.abs(v0(Wo)) ** 2 / 35.0
