"""Secondary (O(beta), cycle-averaged) flow: <Q1>, <P1>(Z), streaming displacements.

With <AB> = Re[A_a conj(B_a)]/2 and the primary profile of primary.py, the integrand of
eq:Q1_avg / eq:P1_avg is
    g(Z) = -1/2 <U_Y0 dV_Z0/dY|_{Y=1}> + int_0^1 Vtilde dY
         = Re[ conj(f1)/4 UY0a conj(P0a') ]  +  Re[ Wo^2 S/(2 gamma) P0a'' conj(P0a') ]
           (effective slip)                    (advective inertia, eq:Vz1T_avg_pde)
where S(Wo) = int_0^1 Y(1-Y)/2 s(Y) dY (womersley.inertia_moment).  Then
    pressure control:  <Q1> = int_0^1 g dZ,  <P1>(Z) = 12 int_0^Z g dZ - 12 Z <Q1>     (eq:Q1_avg, eq:P1_avg)
    flow control:      <Q1> = 0,             <P1>(Z) = -12 int_Z^1 g dZ        (eq:Q1_avg_q_control, eq:P1_avg_q_control)

Methods for int_0^1 Vtilde dY:
  exact  : the closed moment S (Gauss quadrature in Y on Stokes-layer-graded panels);
  bvp    : faithful to the published pipeline: the two-point BVP eq:Vz1T_avg_pde solved in Y at every
           Z quadrature node (scipy solve_bvp, tol = bc_tol = 1e-6, as bvp4c), then integrated in Y;
  approx : Appendix A's parabolic-profile approximation (eq:combined_approx), S = -3|v0|^2/35.
Z integrals (quadrature=):
  exact     (default): without tension, exact/approx use the closed form of int_0^Z P0a conj(P0a') dZ
            (primary.int_P_conj_dP, the conjugate of eq:int_P0as_dP0aDz); bvp (and any tension case) uses
            composite Gauss-Legendre panels between the output stations (subdivided so that
            |rate| * panel <= 0.4), accurate to round-off, so the exact-vs-bvp difference measures the
            Y-problem only;
  published : as the published script FinalPlotting.m: the densities at the output stations Z only
            (default the script's grid linspace(0, 1, PUBLISHED_NZ = 50); Z must run from 0 to 1), then
            <Q1> = trapz and int_0^Z = cumtrapz on those stations (error O(h^2), h = 1/(nz-1)).
Variants (variant=, see variants.py): 'paper' (default) or 'published-script' (no vartheta f1 term in
kappa and in <U_Y>/beta).  The published script's theory is
    streaming(..., variant="published-script", method="bvp", quadrature="published").
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from . import womersley
from .primary import PrimaryProfile, default_Z, int_P_conj_dP, primary_profile
from .variants import check_variant, foundation_coefficient

__all__ = ["StreamingResult", "streaming", "streaming_displacements", "METHODS", "QUADRATURES",
           "PUBLISHED_NZ"]

METHODS = ("exact", "bvp", "approx")
QUADRATURES = ("exact", "published")
PUBLISHED_NZ = 50            # FinalPlotting.m: zmesh = 50 equally spaced points on [0, 1]
_DEFAULT_NZ = 201
_NG = 8                      # Gauss points per Z sub-panel
_BVP_TOL = 1e-6


@dataclass
class StreamingResult:
    kappa: np.ndarray
    Q1: np.ndarray          # <Q1>
    Q1_slip: np.ndarray     # Z-integral of the effective-slip term
    Q1_inertia: np.ndarray  # Z-integral of int_0^1 Vtilde dY
    Z: np.ndarray
    P1: np.ndarray          # <P1>(Z) = <P>/beta
    method: str
    control: str
    primary: PrimaryProfile
    variant: str = "paper"
    quadrature: str = "exact"


def _z_quadrature(edges: np.ndarray, rate: float):
    """Gauss nodes/weights on each interval of `edges`, and the interval index of every node."""
    x, w = np.polynomial.legendre.leggauss(_NG)
    nodes, weights, owner = [], [], []
    for i, (a, b) in enumerate(zip(edges[:-1], edges[1:])):
        m = max(1, int(np.ceil((b - a) * rate / 0.4)))
        sub = np.linspace(a, b, m + 1)
        for sa, sb in zip(sub[:-1], sub[1:]):
            nodes.append(0.5 * (sb - sa) * x + 0.5 * (sa + sb))
            weights.append(0.5 * (sb - sa) * w)
            owner.append(np.full(_NG, i))
    return np.concatenate(nodes), np.concatenate(weights), np.concatenate(owner)


def _slip_density(pr: PrimaryProfile, Zq):
    """-1/2 <U_Y0 dV_Z0/dY|_{Y=1}> = Re[conj(f1)/4 UY0a conj(P0a')] at the nodes Zq."""
    return np.real(0.25 * np.conj(pr.f1)[..., None] * pr.UY(Zq) * np.conj(pr.dP(Zq)))


def _inertia_density_moment(pr: PrimaryProfile, Zq, S):
    """int_0^1 Vtilde dY = Re[Wo^2 S/(2 gamma) P0a'' conj(P0a')] for a Y-moment S(Wo)."""
    c = (pr.Wo ** 2 * S / (2.0 * pr.gamma))[..., None]
    return np.real(c * pr.d2P(Zq) * np.conj(pr.dP(Zq)))


def _hermite_integral(x, u, du):
    """Exact integral of the C^1 cubic Hermite interpolant (what solve_bvp's solution is)."""
    h = np.diff(x)
    return np.sum(h * (u[:-1] + u[1:]) / 2 + h ** 2 * (du[:-1] - du[1:]) / 12)


def _bvp_vtilde_integral(Wo: float, gamma: float, c: complex) -> float:
    """Solve Vtilde'' = F(Y), Vtilde(0) = Vtilde(1) = 0 (eq:Vz1T_avg_pde) with solve_bvp; return int Vtilde dY.

    F(Y) = (Wo^2/gamma) <V_Y0 dV_Z0/dY + V_Z0 dV_Z0/dZ> = -(Wo^2/(2 gamma)) Re[s(Y) c],  c = P0a'' conj(P0a').
    """
    from scipy.integrate import solve_bvp

    pref = -(Wo ** 2) / (2.0 * gamma)

    def fun(Y, y):
        s = womersley.forcing_shape(np.asarray(Wo), Y)
        return np.vstack([y[1], pref * np.real(s * c)])

    def bc(ya, yb):
        return np.array([ya[0], yb[0]])

    Y0 = np.linspace(0.0, 1.0, 21 + int(10 * Wo))
    sol = solve_bvp(fun, bc, Y0, np.zeros((2, Y0.size)), tol=_BVP_TOL, bc_tol=_BVP_TOL,
                    max_nodes=200000)
    if not sol.success:
        raise RuntimeError(f"solve_bvp failed for Wo={Wo}, gamma={gamma}: {sol.message}")
    return _hermite_integral(sol.x, sol.y[0], sol.y[1])


def _inertia_density_bvp(pr: PrimaryProfile, Zq):
    c = pr.d2P(Zq) * np.conj(pr.dP(Zq))                         # shape (..., nq)
    out = np.empty(c.shape, dtype=float)
    Wo_b = np.broadcast_to(pr.Wo[..., None], c.shape)
    g_b = np.broadcast_to(pr.gamma[..., None], c.shape)
    for idx in np.ndindex(c.shape):
        out[idx] = _bvp_vtilde_integral(float(Wo_b[idx]), float(g_b[idx]), complex(c[idx]))
    return out


def _moment(Wo, method):
    """S(Wo) for 'exact' or 'approx', evaluated once per distinct Wo."""
    u, inv = np.unique(np.asarray(Wo, dtype=float), return_inverse=True)
    S = womersley.inertia_moment(u) if method == "exact" else womersley.inertia_moment_approx(u)
    return S[inv].reshape(np.shape(Wo))


def _cumulative_closed(pr: PrimaryProfile, edges, method):
    """int_0^{edge} of the slip and inertia densities from K = int_0^Z P0a conj(P0a') in closed form:
    UY0a = f0 kappa^2 P0a/(i gamma) and P0a'' = kappa^2 P0a (no tension)."""
    K = int_P_conj_dP(pr, edges)
    k2 = (pr.kappa ** 2)[..., None]
    slip = np.real((0.25 * np.conj(pr.f1) * pr.f0 / (1j * pr.gamma))[..., None] * k2 * K)
    S = _moment(pr.Wo, method)
    inert = np.real((pr.Wo ** 2 * S / (2.0 * pr.gamma))[..., None] * k2 * K)
    return slip, inert


def _cumulative_quadrature(pr: PrimaryProfile, edges, method):
    """int_0^{edge} of the densities by composite Gauss quadrature (any primary; the bvp method)."""
    Zq, Wq, owner = _z_quadrature(edges, pr.rate_max)
    slip = _slip_density(pr, Zq)
    if method == "bvp":
        inert = _inertia_density_bvp(pr, Zq)
    else:
        inert = _inertia_density_moment(pr, Zq, _moment(pr.Wo, method))
    M = np.zeros((Zq.size, edges.size - 1))            # node -> interval, with quadrature weights
    M[np.arange(Zq.size), owner] = Wq

    def cumulative(density):
        per_interval = density @ M
        return np.concatenate([np.zeros(density.shape[:-1] + (1,)), np.cumsum(per_interval, -1)], -1)

    return cumulative(slip), cumulative(inert)


def _cumulative_trapezoid(pr: PrimaryProfile, Z, method):
    """int_0^{Z_j} of the densities by the cumulative trapezoidal rule on the stations Z themselves
    (the published script's cumtrapz; its last entry is trapz, i.e. <Q1>)."""
    from scipy.integrate import cumulative_trapezoid

    slip = _slip_density(pr, Z)
    if method == "bvp":
        inert = _inertia_density_bvp(pr, Z)
    else:
        inert = _inertia_density_moment(pr, Z, _moment(pr.Wo, method))
    return (cumulative_trapezoid(slip, Z, axis=-1, initial=0.0),
            cumulative_trapezoid(inert, Z, axis=-1, initial=0.0))


def published_Z(nz: int = PUBLISHED_NZ) -> np.ndarray:
    """The published script's Z grid: nz (default 50) equally spaced stations on [0, 1]."""
    return default_Z(None, nz)


def _stations(Z, nz: Optional[int], quadrature: str) -> np.ndarray:
    """Output stations; for quadrature='published' they are the trapezoid nodes and must span [0, 1]."""
    if nz is None:
        nz = PUBLISHED_NZ if quadrature == "published" else _DEFAULT_NZ
    Z = default_Z(Z, nz)
    if quadrature == "published" and (Z.size < 2 or Z[0] != 0.0 or Z[-1] != 1.0):
        raise ValueError("Z must start at 0 and end at 1 with quadrature='published' "
                         "(the stations are the trapezoid nodes)")
    return Z


def streaming(Wo, gamma, theta, vartheta, *, control: str = "pressure", method: str = "exact",
              Z=None, nz: Optional[int] = None, tension: float = 0.0, variant: str = "paper",
              quadrature: str = "exact") -> StreamingResult:
    """Streaming flux <Q1> and pressure <P1>(Z) (eq:Q1_avg, eq:P1_avg; Appendix B for control='flow').

    Parameters broadcast; Z is the last axis of P1.  Z = [0, 1] gives only <Q1> at the least cost
    (used by sweeps).
    method      'exact' | 'bvp' | 'approx': the Y integral int_0^1 Vtilde dY (module docstring).
    quadrature  'exact' (default): Z integrals to round-off, Z default linspace(0, 1, 201);
                'published': trapz/cumtrapz on the stations Z, default the script's linspace(0, 1, 50).
    variant     'paper' (default) | 'published-script': kappa with or without the vartheta f1 term.
    nz          number of default stations (None: 201, or 50 with quadrature='published').
    The published script's theory: variant='published-script', method='bvp', quadrature='published'.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS} (got {method!r})")
    if quadrature not in QUADRATURES:
        raise ValueError(f"quadrature must be one of {QUADRATURES} (got {quadrature!r})")
    check_variant(variant)
    Z = _stations(Z, nz, quadrature)
    pr = primary_profile(Wo, gamma, theta, vartheta, control, tension, variant)
    if quadrature == "published":
        edges = Z
        I_slip, I_inert = _cumulative_trapezoid(pr, edges, method)
    else:
        edges = np.unique(np.concatenate([[0.0, 1.0], Z]))
        if method != "bvp" and pr.lam2 is None:
            I_slip, I_inert = _cumulative_closed(pr, edges, method)
        else:
            I_slip, I_inert = _cumulative_quadrature(pr, edges, method)
    I_tot = I_slip + I_inert                               # int_0^{edge} g dZ
    at_Z = np.searchsorted(edges, Z)
    G_Z, G_1 = I_tot[..., at_Z], I_tot[..., -1:]
    if control == "pressure":
        Q1_slip, Q1_inertia = I_slip[..., -1], I_inert[..., -1]
        Q1 = Q1_slip + Q1_inertia
        P1 = 12.0 * G_Z - 12.0 * Z * G_1
    else:
        Q1_slip, Q1_inertia = I_slip[..., -1], I_inert[..., -1]   # reported; <Q1> itself is 0
        Q1 = np.zeros_like(Q1_slip)
        P1 = 12.0 * (G_Z - G_1)
    return StreamingResult(kappa=pr.kappa, Q1=Q1, Q1_slip=Q1_slip, Q1_inertia=Q1_inertia, Z=Z, P1=P1,
                           method=method, control=control, primary=pr, variant=variant,
                           quadrature=quadrature)


def streaming_displacements(Wo, theta, vartheta, Z, P1, uz_shear, uz_grad, f1_mode: str = "steady",
                            variant: str = "paper"):
    """<U_Y>/beta and <U_Z>/beta from <P1>(Z) (eq:combined_foundation_avg).

    <U_Y>/beta = <P1> - (theta - vartheta f1) <P1>'',   <U_Z>/beta = (eps_s h0/(C_W G) f1 - eps_s vartheta_hat) <P1>',
    derivatives by second-order finite differences on Z (as the paper).  The cycle-averaged flow is
    steady, so its wall shear per unit -d<P1>/dZ is the Poiseuille value f1(Wo -> 0) = -1/2
    (f1_mode='steady', default); f1_mode='wo' uses Re f1(Wo), the literal reading of the equation.
    variant='published-script': <U_Y>/beta = <P1> - theta <P1>'' (the script's TimeAvgUyTheory); <U_Z>/beta
    is the paper's under both variants (the script has no <U_Z> theory).
    """
    check_variant(variant)
    Z = np.asarray(Z, dtype=float)
    P1 = np.asarray(P1, dtype=float)
    if f1_mode == "steady":
        F1 = -0.5
    elif f1_mode == "wo":
        F1 = float(np.real(womersley.f1(np.asarray(float(Wo)))))
    else:
        raise ValueError(f"f1_mode must be 'steady' or 'wo' (got {f1_mode!r})")
    dP = np.gradient(P1, Z, edge_order=2, axis=-1)
    d2P = np.gradient(dP, Z, edge_order=2, axis=-1)
    UY1 = P1 - foundation_coefficient(theta, vartheta, F1, variant) * d2P
    UZ1 = (uz_shear * F1 - uz_grad) * dP
    return UY1, UZ1
