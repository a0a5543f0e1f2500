"""Weak forms of the ALE-FSI model (paper Sec. "Computational model and simulation approach").

Kinematic frames (Kamensky's notation): y is the static reference mesh, x = y + uhat the spatial
(deformed) mesh, X the material frame of the solid (= y, since the mesh follows the solid).
    grad_x(f) = grad_y(f) . inv(grad_y x),   det_dxdy = det(grad_y x).
Every residual is posed on the reference domain; each piece has a name and R_fs is their sum.

The pieces are functions of UFL expressions.  The time derivatives -- the fluid acceleration
dv/dt|_y, the mesh velocity vhat = duhat/dt|_y -- and the solid displacement u_s are arguments,
not built here, so one set of forms serves every time scheme (alefsi.timedomain.residual assembles
them with the scheme's coefficients) and the frequency-domain methods (d/dt an argument: the
perturbation solves, harmonic balance's spectral derivative).
The time step enters only the stabilisation parameter tau_M (`dt_stab`).

The solid has two forms (Numerics.solid_form; docs/solid.md): the paper's displacement solid
(S = S(F) of SOLID_LAWS) and a mixed displacement-pressure solid (MIXED_SOLID_LAWS) for a nearly
incompressible or incompressible layer: a solid pressure p_s (positive in compression) carries the
volumetric stress, S = S_dev(F) - p_s dV/dE, and the constraint g(F) + p_s/kappa = 0 (kappa = K or
lambda, 1/kappa = 0 at nu = 0.5) is its own row, stabilised for the equal-order P1/P1 pair by the
polynomial pressure projection of Dohrmann & Bochev (2004) (`pressure_projection`).
"""
from __future__ import annotations

from dataclasses import dataclass

from ufl import Identity, Jacobian, det, dot, grad, inner, inv, sqrt, sym, tr

from .mesh import Ids

__all__ = ["neo_hookean_S", "svk_S", "mesh_motion_S", "SOLID_LAWS", "neo_hookean_S_mixed",
           "neo_hookean_constraint", "svk_S_mixed", "svk_constraint", "MIXED_SOLID_LAWS",
           "pressure_projection", "Kinematics", "Material", "Measures", "fluid_residual", "fluid_sum",
           "FLUID_PIECES", "solid_residual", "mesh_residual", "fluid_structure"]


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


def mesh_motion_S(F_hat):
    """Fictitious mesh elasticity: S_hat = K tr(E) I + 2 mu (E - tr(E)/3 I), K = mu = det(F_hat)^-3."""
    d = F_hat.ufl_shape[0]
    E = 0.5 * (F_hat.T * F_hat - Identity(d))
    K = mu = det(F_hat) ** (-3)
    return K * tr(E) * Identity(d) + 2.0 * mu * (E - tr(E) / 3.0 * Identity(d))


# Numerics.solid's choices -> the second Piola-Kirchhoff stress S(F, mu, lambda, K)
SOLID_LAWS = {"neohookean": lambda F, mu, lam, K: neo_hookean_S(F, mu, K),
              "svk": lambda F, mu, lam, K: svk_S(F, mu, lam)}


# --------------------------------------------------------------------------- the mixed solid's laws
def neo_hookean_S_mixed(F, mu, p_s):
    """eq:2nd piola stress with its volumetric part K J (J-1) C^{-1} carried by the solid pressure
    p_s = -K (J - 1):  S = mu J^{-2/3} (I - I1/3 C^{-1}) - p_s J C^{-1}, plane strain."""
    d = F.ufl_shape[0]
    J = det(F)
    C = F.T * F
    Cinv = inv(C)
    return mu * J ** (-2.0 / 3.0) * (Identity(d) - _I1_plane_strain(C) / 3.0 * Cinv) - p_s * J * Cinv


def neo_hookean_constraint(F, p_s, inv_K):
    """The mixed neo-Hookean solid's volume constraint: (J - 1) + p_s/K (= 0; 1/K = 0 at nu = 0.5)."""
    return (det(F) - 1.0) + p_s * inv_K


def svk_S_mixed(F, mu, p_s):
    """St Venant-Kirchhoff with the solid pressure p_s = -lambda tr(E):  S = 2 mu E - p_s I."""
    d = F.ufl_shape[0]
    E = 0.5 * (F.T * F - Identity(d))
    return 2.0 * mu * E - p_s * Identity(d)


def svk_constraint(F, p_s, inv_lam):
    """The mixed SVK solid's constraint: tr(E) + p_s/lambda (= 0; 1/lambda = 0 at nu = 0.5).  Its
    incompressible limit is tr E = 0, which is det F = 1 to first order in the strain only: SVK's own
    lambda -> infinity limit (docs/solid.md)."""
    d = F.ufl_shape[0]
    E = 0.5 * (F.T * F - Identity(d))
    return tr(E) + p_s * inv_lam


# Numerics.solid's choices -> (S(F, mu, p_s), constraint(F, p_s, 1/kappa), the Material field of 1/kappa)
MIXED_SOLID_LAWS = {"neohookean": (neo_hookean_S_mixed, neo_hookean_constraint, "inv_K_s"),
                    "svk": (svk_S_mixed, svk_constraint, "inv_lam_s")}


def pressure_projection(p, q, dx):
    """Dohrmann-Bochev polynomial pressure projection of equal-order P1 pressures on triangles:
    int (p - Pi0 p)(q - Pi0 q) dx, Pi0 the cell mean (the L2 projection onto constants).  For P1 the
    cell mean is the centroid value, so per cell int (p - pbar)(q - qbar) = int p q - |K| p(c) q(c):
    the exact integral (quadrature degree 2) minus the one-point centroid rule (degree 1)."""
    return p * q * dx(degree=2) - p * q * dx(degree=1)


# --------------------------------------------------------------------------- ingredients
class Kinematics:
    """The ALE map y -> x = y + uhat and the operators of the spatial frame."""

    def __init__(self, uhat):
        d = uhat.ufl_shape[0]
        self.I = Identity(d)
        self.dxdy = self.I + grad(uhat)          # grad_y x = F_hat
        self.det_dxdy = det(self.dxdy)
        self.dydx = inv(self.dxdy)

    def grad_x(self, f):
        return dot(grad(f), self.dydx)

    def div_x(self, f):
        return tr(self.grad_x(f))

    def nanson(self, n_y):
        """n_x dGamma_x / dGamma_y = det(F_hat) F_hat^{-T} n_y (Nanson's formula)."""
        return self.det_dxdy * dot(self.dydx.T, n_y)


@dataclass(frozen=True)
class Material:
    """Material constants of the case (dolfin Constants, scaled units), the solid law and its form
    ("displacement": lam_s and K_s; "mixed": their inverses inv_lam_s, inv_K_s, 0 at nu = 0.5)."""
    rho_f: object
    mu_f: object
    rho_s: object
    mu_s: object
    lam_s: object
    K_s: object
    C_I: object          # inverse-estimate constant of the stabilisation
    law: str
    form: str = "displacement"
    inv_lam_s: object = None
    inv_K_s: object = None

    @classmethod
    def of(cls, case, numerics) -> "Material":
        import dolfin
        c = dolfin.Constant
        form = numerics.solid_form_for(case.nu)
        if form == "mixed":
            return cls(rho_f=c(case.rho_f), mu_f=c(case.mu_f), rho_s=c(case.rho_s),
                       mu_s=c(case.mu_s), lam_s=None, K_s=None, C_I=c(numerics.C_I),
                       law=numerics.solid, form=form, inv_lam_s=c(case.inv_lambda_s),
                       inv_K_s=c(case.inv_K_s))
        return cls(rho_f=c(case.rho_f), mu_f=c(case.mu_f), rho_s=c(case.rho_s), mu_s=c(case.mu_s),
                   lam_s=c(case.lambda_s), K_s=c(case.K_s), C_I=c(numerics.C_I), law=numerics.solid)

    def assign(self, case) -> None:
        """The constants of another case of the same form (a sweep on one mesh)."""
        pairs = [(self.rho_f, case.rho_f), (self.mu_f, case.mu_f), (self.rho_s, case.rho_s),
                 (self.mu_s, case.mu_s)]
        if self.form == "mixed":
            pairs += [(self.inv_lam_s, case.inv_lambda_s), (self.inv_K_s, case.inv_K_s)]
        else:
            pairs += [(self.lam_s, case.lambda_s), (self.K_s, case.K_s)]
        for const, value in pairs:
            const.assign(value)


@dataclass(frozen=True)
class Measures:
    """Integration measures of the reference domain (alefsi.fem.mesh.Ids) and its outward normal."""
    dx_f: object
    dx_s: object
    ds_in: object
    ds_out: object
    n_y: object
    domain: object       # the UFL domain (for the reference-cell Jacobian of the metric)

    @classmethod
    def of(cls, cm) -> "Measures":
        import dolfin
        dx = dolfin.Measure("dx", domain=cm.mesh, subdomain_data=cm.cells)
        ds = dolfin.Measure("ds", domain=cm.mesh, subdomain_data=cm.facets)
        return cls(dx_f=dx(Ids.FLUID), dx_s=dx(Ids.SOLID), ds_in=ds(Ids.INLET),
                   ds_out=ds(Ids.OUTLET), n_y=dolfin.FacetNormal(cm.mesh),
                   domain=cm.mesh.ufl_domain())


# --------------------------------------------------------------------------- residual pieces
def fluid_residual(kin: Kinematics, mat: Material, dm: Measures, v, p, dvdt, vhat, w, q, p_in,
                   dt_stab, end_bc: str = "traction", split: bool = False, r_M_extra=None) -> dict:
    """Named pieces of the fluid residual on the reference domain (eq:weak fluid + stabilisation).

    v, p: velocity and pressure; dvdt = dv/dt|_y, vhat = duhat/dt|_y (the mesh velocity); w, q the
    test functions; p_in the inlet pressure; dt_stab the time step inside tau_M.
    end_bc: "traction" (the paper's: sigma_f n_x = -p_in n_x at the inlet, 0 at the outlet, with the
    symmetric viscous stress: its shear part forces mu (dv_z/dy + dv_y/dz) = 0 on the end faces,
    which developed (Womersley) flow does not satisfy, so an end layer of ~0.1-0.2 h0 forms) or
    "do-nothing" (the piece `end_transpose` = -mu (grad_x v)^T n_x . w on inlet and outlet: the
    natural condition becomes -p n_x + mu grad_x v n_x = -p_in n_x, which developed flow satisfies;
    docs/validity.md).
    Pieces: galerkin, supg_pspg, lsic, backflow, inlet_traction (+ end_transpose).  split=True
    splits the Galerkin and SUPG/PSPG parts further (the same terms; their sum differs from the
    unsplit one in round-off only): gal_inertia rho dv/dt . w, gal_advection rho (grad_x v)(v - vhat)
    . w, gal_viscous 2 mu sym(grad_x v) : grad_x w, gal_pressure -p I : grad_x w, gal_contin
    q div_x v, supg tau_M r_M . (grad_x w)(v - vhat), pspg tau_M r_M . grad_x q / rho (bench/
    split_mean.py).  r_M_extra: a UFL vector added to the strong momentum residual r_M (e.g. a
    reconstructed viscous term; None: the paper's r_M)."""
    rho_f, mu_f = mat.rho_f, mat.mu_f
    grad_x, div_x, I, det_dxdy = kin.grad_x, kin.div_x, kin.I, kin.det_dxdy
    dx = dm.dx_f
    v_adv = v - vhat                            # convective velocity relative to the mesh
    advection = dot(grad_x(v), v_adv)
    DvDt = dvdt + advection                     # material acceleration in the ALE frame
    sigma_f = 2.0 * mu_f * sym(grad_x(v)) - p * I

    # stabilisation (Bazilevs-Takizawa-Tezduyar), deformed-mesh metric G = dxi/dx^T dxi/dx
    dxi_dx = inv(Jacobian(dm.domain)) * kin.dydx
    G = dxi_dx.T * dxi_dx
    nu_f = mu_f / rho_f
    tau_M = 1.0 / sqrt(4.0 / dt_stab ** 2 + dot(v_adv, G * v_adv) + mat.C_I * nu_f ** 2 * inner(G, G))
    tau_C = 1.0 / (tau_M * tr(G))
    # strong momentum residual; div_x(viscous stress) vanishes for P1 on piecewise-affine x
    r_M = rho_f * DvDt + grad_x(p)
    if r_M_extra is not None:
        r_M = r_M + r_M_extra

    if split:
        pieces = {"gal_inertia": rho_f * dot(dvdt, w) * det_dxdy * dx,
                  "gal_advection": rho_f * dot(advection, w) * det_dxdy * dx,
                  "gal_viscous": inner(2.0 * mu_f * sym(grad_x(v)), grad_x(w)) * det_dxdy * dx,
                  "gal_pressure": inner(-p * I, grad_x(w)) * det_dxdy * dx,
                  "gal_contin": q * div_x(v) * det_dxdy * dx,
                  "supg": inner(tau_M * r_M, dot(grad_x(w), v_adv)) * det_dxdy * dx,
                  "pspg": inner(tau_M * r_M, grad_x(q) / rho_f) * det_dxdy * dx}
    else:
        pieces = {"galerkin": (rho_f * dot(DvDt, w) + inner(sigma_f, grad_x(w)) + q * div_x(v))
                  * det_dxdy * dx,
                  "supg_pspg": inner(tau_M * r_M, dot(grad_x(w), v_adv) + grad_x(q) / rho_f)
                  * det_dxdy * dx}
    pieces["lsic"] = tau_C * rho_f * div_x(v) * div_x(w) * det_dxdy * dx

    # boundary terms with Nanson's formula: backflow at the outlet, inlet traction p_in n_x
    nanson = kin.nanson(dm.n_y)
    a_n = dot(v_adv, nanson)
    a_n_minus = 0.5 * (a_n - abs(a_n))
    pieces["backflow"] = -rho_f * a_n_minus * dot(v, w) * dm.ds_out
    pieces["inlet_traction"] = p_in * dot(nanson, w) * dm.ds_in
    if end_bc == "do-nothing":
        pieces["end_transpose"] = -mu_f * dot(dot(grad_x(v).T, nanson), w) * (dm.ds_in + dm.ds_out)
    return pieces


def solid_residual(mat: Material, dm: Measures, u_s, dvdt, w, p_s=None, q_s=None):
    """eq:weak solid: rho_s dv/dt|_X . w + F S : grad_X w on the solid (X = y there).

    The mixed solid (mat.form "mixed"; p_s the solid pressure, q_s its test function) adds the
    constraint row, in stress units (times mu_s) and with the pressure projection:
        - mu_s [g(F) + p_s/kappa] q_s - (p_s - Pi0 p_s)(q_s - Pi0 q_s)
    (g = J - 1, kappa = K for neo-Hookean; g = tr E, kappa = lambda for SVK): the perturbed-Lagrangian
    saddle point of W_dev(F) - p_s g(F) - p_s^2/(2 kappa), its row scaled by mu_s, with the
    Dohrmann-Bochev term -(1/mu_s) int (p_s - Pi0 p_s)(q_s - Pi0 q_s) of the same sign as -1/kappa."""
    grad_X, dX = grad, dm.dx_s
    F = Identity(u_s.ufl_shape[0]) + grad_X(u_s)
    if mat.form != "mixed":
        S = SOLID_LAWS[mat.law](F, mat.mu_s, mat.lam_s, mat.K_s)
        return (mat.rho_s * dot(dvdt, w) + inner(F * S, grad_X(w))) * dX
    stress, constraint, inverse_modulus = MIXED_SOLID_LAWS[mat.law]
    S = stress(F, mat.mu_s, p_s)
    momentum = (mat.rho_s * dot(dvdt, w) + inner(F * S, grad_X(w))) * dX
    volume = -mat.mu_s * constraint(F, p_s, getattr(mat, inverse_modulus)) * q_s * dX
    return momentum + volume - pressure_projection(p_s, q_s, dX)


def mesh_residual(dm: Measures, uhat, w_m):
    """Jacobian-stiffened fictitious elasticity of the mesh on the fluid region (test function w_m)."""
    F_hat = Identity(uhat.ufl_shape[0]) + grad(uhat)
    return inner(F_hat * mesh_motion_S(F_hat), grad(w_m)) * dm.dx_f


# the order in which fluid_sum adds the pieces (the split ones in place of their group)
FLUID_PIECES = ("galerkin", "gal_inertia", "gal_advection", "gal_viscous", "gal_pressure", "gal_contin",
                "supg_pspg", "supg", "pspg", "lsic", "backflow", "end_transpose", "inlet_traction")


def fluid_sum(pieces: dict, backflow: bool = True):
    """The fluid residual: the sum of its named pieces in the order FLUID_PIECES (the outlet
    backflow term unless backflow is False; the end condition's transpose term when
    fluid_residual made one)."""
    terms = [pieces[k] for k in FLUID_PIECES if k in pieces and (backflow or k != "backflow")]
    R = terms[0]
    for t in terms[1:]:
        R = R + t
    return R


def fluid_structure(mat: Material, dm: Measures, numerics, v, p, uhat, dvdt, vhat, u_s, w, q, p_in,
                    dt_stab, split: bool = False, p_s=None, q_s=None) -> tuple:
    """eq:fluid-solid residual, the part every method shares: (pieces, R_f, R_s) with the fluid
    residual's named pieces on the mesh map x = y + uhat (fluid_residual, numerics.end_bc; split:
    the finer pieces), their sum R_f (fluid_sum, numerics.backflow) and the solid residual R_s with
    the solid displacement u_s (solid_residual: uhat in the monolithic layout, the time scheme's
    u_s(v) in the quasi-direct one; p_s, q_s: the mixed solid's pressure and its test function)."""
    pieces = fluid_residual(Kinematics(uhat), mat, dm, v, p, dvdt, vhat, w, q, p_in, dt_stab,
                            end_bc=numerics.end_bc, split=split)
    if p_s is None:
        solid = solid_residual(mat, dm, u_s, dvdt, w)
    else:
        solid = solid_residual(mat, dm, u_s, dvdt, w, p_s, q_s)
    return pieces, fluid_sum(pieces, numerics.backflow), solid
