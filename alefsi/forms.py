"""Weak forms of the ALE-FSI model (paper Sec. "Computational model and simulation approach").

Kinematic frames (Kamensky's notation): y is the static reference mesh, x = y + uhat the spatial
(deformed) mesh, X the material frame of the solid (= y, since the mesh follows the solid).
    grad_x(f) = grad_y(f) . inv(grad_y x),   det_dxdy = det(grad_y x).
Every residual is posed on the reference domain; each piece has a name and R_fs is their sum.
"""
from __future__ import annotations

from dataclasses import dataclass

import ufl
from ufl import Identity, Jacobian, det, dot, grad, inner, inv, sqrt, sym, tr

from .mesh import Ids

__all__ = ["neo_hookean_S", "svk_S", "linear_S", "mesh_motion_S", "solid_S", "FSIForms",
           "build_forms"]


# --------------------------------------------------------------------------- material laws
def _I1_plane_strain(C):
    """First invariant of the 3x3 right Cauchy-Green tensor with unit out-of-plane stretch."""
    return tr(C) + 1.0


def neo_hookean_S(F, mu, K):
    """eq:2nd piola stress: S = mu J^{-2/3} (I - I1/3 C^{-1}) + K J (J-1) C^{-1}, plane strain."""
    d = F.ufl_shape[0]
    J = det(F)
    C = F.T * F
    Cinv = inv(C)
    return mu * J ** (-2.0 / 3.0) * (Identity(d) - _I1_plane_strain(C) / 3.0 * Cinv) \
        + K * J * (J - 1.0) * Cinv


def svk_S(F, mu, lam):
    """St Venant-Kirchhoff: S = lambda tr(E) I + 2 mu E, E = (C - I)/2."""
    d = F.ufl_shape[0]
    E = 0.5 * (F.T * F - Identity(d))
    return lam * tr(E) * Identity(d) + 2.0 * mu * E


def linear_S(grad_u, mu, lam):
    """Linear elasticity (small strain): sigma = lambda tr(eps) I + 2 mu eps, eps = sym(grad u)."""
    d = grad_u.ufl_shape[0]
    eps = sym(grad_u)
    return lam * tr(eps) * Identity(d) + 2.0 * mu * eps


def mesh_motion_S(F_hat):
    """Fictitious mesh elasticity: S_hat = K tr(E) I + 2 mu (E - tr(E)/3 I), K = mu = det(F_hat)^-3."""
    d = F_hat.ufl_shape[0]
    E = 0.5 * (F_hat.T * F_hat - Identity(d))
    K = mu = det(F_hat) ** (-3)
    return K * tr(E) * Identity(d) + 2.0 * mu * (E - tr(E) / 3.0 * Identity(d))


def solid_S(law: str, F, mu, lam, K):
    if law == "neohookean":
        return neo_hookean_S(F, mu, K)
    if law == "svk":
        return svk_S(F, mu, lam)
    raise ValueError(f"solid law must be 'neohookean' or 'svk' (got {law!r})")


# --------------------------------------------------------------------------- forms
@dataclass
class FSIForms:
    R_fs: object          # fluid-structure residual (unknown vp)
    J_fs: object
    R_mesh: object        # mesh-motion residual (unknown uhat)
    J_mesh: object
    pieces: dict          # named residual pieces (for inspection / tests)


def build_forms(cm, case, numerics, W, Vm, vp, vp_old, uhat, uhat_old, dt, p_in, *,
                vp_old2=None, uhat_old2=None, ddt_coeffs=None) -> FSIForms:
    """R_fs = Galerkin + SUPG/PSPG + LSIC + backflow + inlet traction + solid (eq:fluid-solid residual);
    R_mesh = fictitious elasticity on the fluid region (solid region set by Dirichlet values).

    Time derivatives: d/dt|_y f ~ (a0 f^{n+1} + a1 f^n + a2 f^{n-1}) / dt, with
    ddt_coeffs = (a0, a1, a2) dolfin Constants (alefsi.schemes; set per step by the solver).
    Without `ddt_coeffs` (or the second history levels vp_old2, uhat_old2) the forms are the
    paper's backward Euler."""
    import dolfin
    mesh = cm.mesh
    dx = dolfin.Measure("dx", domain=mesh, subdomain_data=cm.cells)
    ds = dolfin.Measure("ds", domain=mesh, subdomain_data=cm.facets)
    dx_f, dx_s = dx(Ids.FLUID), dx(Ids.SOLID)
    n_y = dolfin.FacetNormal(mesh)

    rho_f = dolfin.Constant(case.rho_f)
    mu_f = dolfin.Constant(case.mu_f)
    rho_s = dolfin.Constant(case.rho_s)
    mu_s = dolfin.Constant(case.mu_s)
    lam_s = dolfin.Constant(case.lambda_s)
    K_s = dolfin.Constant(case.K_s)
    C_I = dolfin.Constant(numerics.C_I)

    v, p = ufl.split(vp)
    v_old, _ = ufl.split(vp_old)
    if ddt_coeffs is None or vp_old2 is None or uhat_old2 is None:     # backward Euler: a = (1, -1, 0)
        a0, a1, a2 = dolfin.Constant(1.0), dolfin.Constant(-1.0), dolfin.Constant(0.0)
        v_old2, uhat_old2 = v_old, uhat_old
    else:
        a0, a1, a2 = ddt_coeffs
        v_old2, _ = ufl.split(vp_old2)

    def ddt(f, f_old, f_old2):
        """d f/dt|_y at t_{n+1} (the scheme's coefficient set)."""
        return (a0 * f + a1 * f_old + a2 * f_old2) / dt
    w, q = dolfin.TestFunctions(W)

    # ---- kinematics: y (reference), x = y + uhat (spatial)
    d = 2
    I = Identity(d)
    dxdy = I + grad(uhat)              # grad_y x
    det_dxdy = det(dxdy)
    dydx = inv(dxdy)

    def grad_x(f):
        return dot(grad(f), dydx)

    def div_x(f):
        return tr(grad_x(f))

    vhat = ddt(uhat, uhat_old, uhat_old2)   # mesh velocity dx/dt|_y
    dvdt = ddt(v, v_old, v_old2)            # fluid acceleration dv/dt|_y
    a = v - vhat                            # convective velocity relative to the mesh

    # ---- fluid: Galerkin part of eq:weak fluid
    sigma_f = 2.0 * mu_f * sym(grad_x(v)) - p * I
    res_fluid_gal = (rho_f * dot(dvdt + dot(grad_x(v), a), w) + inner(sigma_f, grad_x(w))
                     + q * div_x(v)) * det_dxdy * dx_f

    # ---- stabilisation (Bazilevs-Takizawa-Tezduyar), deformed-mesh metric G = dxi/dx^T dxi/dx
    dxi_dy = inv(Jacobian(mesh))
    dxi_dx = dxi_dy * dydx
    G = dxi_dx.T * dxi_dx
    nu_f = mu_f / rho_f
    tau_M = 1.0 / sqrt(4.0 / dt ** 2 + dot(a, G * a) + C_I * nu_f ** 2 * inner(G, G))
    tau_C = 1.0 / (tau_M * tr(G))
    # strong momentum residual; div_x(viscous stress) vanishes for P1 on piecewise-affine x
    r_M = rho_f * (dvdt + dot(grad_x(v), a)) + grad_x(p)
    res_supg_pspg = inner(tau_M * r_M, dot(grad_x(w), a) + grad_x(q) / rho_f) * det_dxdy * dx_f
    res_lsic = tau_C * rho_f * div_x(v) * div_x(w) * det_dxdy * dx_f

    # ---- boundary terms, Nanson: n_x dGamma_x = det(F_hat) F_hat^{-T} n_y dGamma_y
    nanson = det_dxdy * dot(dydx.T, n_y)
    a_n = dot(a, nanson)
    a_n_minus = 0.5 * (a_n - abs(a_n))
    res_backflow = -rho_f * a_n_minus * dot(v, w) * ds(Ids.OUTLET)
    res_inlet = p_in * dot(nanson, w) * ds(Ids.INLET)

    # ---- solid: eq:weak solid; v = du_s/dt|_X with the same scheme gives
    #      u_s = (dt v - a1 uhat_old - a2 uhat_old2) / a0  (backward Euler: uhat_old + dt v)
    u_s = (dt * v - a1 * uhat_old - a2 * uhat_old2) / a0
    F = I + grad(u_s)
    S = solid_S(numerics.solid, F, mu_s, lam_s, K_s)
    res_solid = (rho_s * dot(dvdt, w) + inner(F * S, grad(w))) * dx_s

    R_fs = res_fluid_gal + res_supg_pspg + res_lsic + res_backflow + res_inlet + res_solid
    J_fs = dolfin.derivative(R_fs, vp)

    # ---- mesh motion (fluid region only)
    what = dolfin.TestFunction(Vm)
    F_hat = dxdy
    R_mesh = inner(F_hat * mesh_motion_S(F_hat), grad(what)) * dx_f
    J_mesh = dolfin.derivative(R_mesh, uhat)

    pieces = {"fluid_galerkin": res_fluid_gal, "supg_pspg": res_supg_pspg, "lsic": res_lsic,
              "backflow": res_backflow, "inlet_traction": res_inlet, "solid": res_solid}
    return FSIForms(R_fs=R_fs, J_fs=J_fs, R_mesh=R_mesh, J_mesh=J_mesh, pieces=pieces)
