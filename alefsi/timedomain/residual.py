"""The time-domain residual: the fluid, solid and mesh pieces of alefsi.fem.forms with the time
scheme's derivatives (alefsi.timedomain.schemes) on the time levels, split into the quasi-direct
blocks (fluid-structure for (v, p), mesh motion for uhat).
"""
from __future__ import annotations

from dataclasses import dataclass

import ufl

from alefsi.fem.forms import Material, Measures, fluid_structure, mesh_residual

from .schemes import solid_displacement, time_derivative

__all__ = ["FSIForms", "time_domain_forms"]


@dataclass
class FSIForms:
    R_fs: object          # fluid-structure residual (unknown vp)
    J_fs: object
    R_mesh: object        # mesh-motion residual (unknown uhat)
    J_mesh: object
    inlet_load: object    # the inlet-traction piece alone (the scale of the residuals)
    inlet_unit: object    # the same per unit inlet pressure: dR_fs/dp_in (flow-rate control)
    inflow: object        # the inflow rate int_inlet v.(-n_y) as a linear functional of (v, p)


def time_domain_forms(cm, case, numerics, W, Vm, levels: dict, a, dt, p_in) -> FSIForms:
    """R_fs = Galerkin + SUPG/PSPG + LSIC + backflow + inlet traction + solid (eq:fluid-solid residual);
    R_mesh = fictitious elasticity on the fluid region (solid region set by Dirichlet values).

    levels: the Functions "vp", "vp_old", "vp_old2", "uhat", "uhat_old", "uhat_old2" (t_{n+1}, t_n,
    t_{n-1}; vp holds (v, p, p_s) for the mixed solid: p_s joins the fluid-structure block, it has
    no time derivative); a = (a0, a1, a2) the scheme's coefficients (dolfin Constants, set per step):
    d/dt|_y f ~ (a0 f^{n+1} + a1 f^n + a2 f^{n-1}) / dt, and the solid's u_s from the same
    coefficients (alefsi.timedomain.schemes)."""
    import dolfin
    mat, dm = Material.of(case, numerics), Measures.of(cm)
    mixed = mat.form == "mixed"            # (v, p, p_s) in W: the mixed solid's pressure last
    v, p, *p_s = ufl.split(levels["vp"])
    v_n = ufl.split(levels["vp_old"])[0]
    v_nm1 = ufl.split(levels["vp_old2"])[0]
    uhat, uhat_n, uhat_nm1 = levels["uhat"], levels["uhat_old"], levels["uhat_old2"]
    w, q, *q_s = dolfin.TestFunctions(W)

    dvdt = time_derivative(a, dt, v, v_n, v_nm1)            # fluid acceleration dv/dt|_y
    vhat = time_derivative(a, dt, uhat, uhat_n, uhat_nm1)   # mesh velocity dx/dt|_y
    u_s = solid_displacement(a, dt, v, uhat_n, uhat_nm1)     # v = du_s/dt|_X, same scheme

    # tau_M's time step: the step's own (it follows the recovery's sub-steps) or a fixed one
    dt_stab = dt if numerics.stab_steps_per_cycle is None else dolfin.Constant(numerics.stab_dt)
    fluid, R_f, R_s = fluid_structure(mat, dm, numerics, v, p, uhat, dvdt, vhat, u_s, w, q, p_in,
                                      dt_stab, p_s=p_s[0] if mixed else None,
                                      q_s=q_s[0] if mixed else None)
    R_fs = R_f + R_s
    R_mesh = mesh_residual(dm, uhat, dolfin.TestFunction(Vm))
    return FSIForms(R_fs=R_fs, J_fs=dolfin.derivative(R_fs, levels["vp"]), R_mesh=R_mesh,
                    J_mesh=dolfin.derivative(R_mesh, uhat), inlet_load=fluid["inlet_traction"],
                    inlet_unit=ufl.replace(fluid["inlet_traction"], {p_in: dolfin.Constant(1.0)}),
                    inflow=dolfin.derivative(dolfin.dot(v, -dm.n_y) * dm.ds_in, levels["vp"]))
