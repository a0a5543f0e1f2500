"""The perturbation FEM's mean <P>/beta split by residual piece (issue 21 item 2, docs/validity.md).

    python bench/split_mean.py [backflow|nobackflow] [nz ny_fluid] [traction|do-nothing]

prints the device's <P>/beta at a few stations for each piece (they add up to the total: the mean
problem is linear in its forcing) and the theory's; writes bench/results/split_mean_<tag>.json.
The fluid residual of alefsi/fem/forms.py is rebuilt here piece by piece (same expressions), with the
Galerkin part and the SUPG/PSPG part split further:
  gal_inertia   rho dv/dt . w det                 (quadratic part: rho dvdt.w div uhat)
  gal_advection rho (grad_x v (v - vhat)) . w det (quadratic part: rho (grad v)(v - vhat) . w)
  gal_viscous   2 mu sym(grad_x v) : grad_x w det
  gal_pressure  -p I : grad_x w det
  gal_contin    q div_x v det
  supg          tau_M r_M . (grad_x w (v - vhat))
  pspg          tau_M r_M . grad_x q / rho
  lsic, backflow, inlet_traction as in forms.py
The mean problem is linear in its forcing, so the parts add up to <w2>.
"""
from __future__ import annotations

import numpy as np

from alefsi.case import Case, preset
from theory.params import PhysicalCase

DEVICE = dict(h0=60e-6, b0=120e-6, l=3e-3, E=1.2e6, nu=0.45, rho_f=1000.0, mu_f=1e-3, omega=314.159,
              p0=2000.0)


def device_case(**over) -> Case:
    kw = dict(DEVICE, **over)
    return Case.from_physical(PhysicalCase(**kw), label="issue-21 device")


def fluid_pieces(kin, mat, dm, v, p, dvdt, vhat, w, q, p_in, dt_stab, supg_viscous=None,
                 end_bc="traction"):
    """forms.fluid_residual with the Galerkin and SUPG/PSPG parts split (same expressions).
    supg_viscous: an optional UFL vector added to the strong residual r_M (a consistent viscous
    term -div_x(2 mu sym grad_x v) reconstructed from a projection); None = the paper's r_M."""
    import ufl
    from ufl import Jacobian, dot, inner, inv, sqrt, sym, tr
    rho_f, mu_f = mat.rho_f, mat.mu_f
    grad_x, div_x, I, det_dxdy = kin.grad_x, kin.div_x, kin.I, kin.det_dxdy
    v_adv = v - vhat
    DvDt = dvdt + dot(grad_x(v), v_adv)
    dx = dm.dx_f
    out = {
        "gal_inertia": rho_f * dot(dvdt, w) * det_dxdy * dx,
        "gal_advection": rho_f * dot(dot(grad_x(v), v_adv), w) * det_dxdy * dx,
        "gal_viscous": inner(2.0 * mu_f * sym(grad_x(v)), grad_x(w)) * det_dxdy * dx,
        "gal_pressure": inner(-p * I, grad_x(w)) * det_dxdy * dx,
        "gal_contin": q * div_x(v) * det_dxdy * dx,
    }
    dxi_dx = inv(Jacobian(dm.domain)) * kin.dydx
    G = dxi_dx.T * dxi_dx
    nu_f = mu_f / rho_f
    tau_M = 1.0 / sqrt(4.0 / dt_stab ** 2 + dot(v_adv, G * v_adv) + mat.C_I * nu_f ** 2 * inner(G, G))
    tau_C = 1.0 / (tau_M * tr(G))
    r_M = rho_f * DvDt + grad_x(p)
    if supg_viscous is not None:
        r_M = r_M + supg_viscous
    out["supg"] = inner(tau_M * r_M, dot(grad_x(w), v_adv)) * det_dxdy * dx
    out["pspg"] = inner(tau_M * r_M, grad_x(q) / rho_f) * det_dxdy * dx
    out["lsic"] = tau_C * rho_f * div_x(v) * div_x(w) * det_dxdy * dx
    nanson = kin.nanson(dm.n_y)
    a_n = dot(v_adv, nanson)
    a_n_minus = 0.5 * (a_n - abs(a_n))
    out["backflow"] = -rho_f * a_n_minus * dot(v, w) * dm.ds_out
    out["inlet_traction"] = p_in * dot(nanson, w) * dm.ds_in
    if end_bc == "do-nothing":
        # subtract the transpose part of the viscous traction on inlet and outlet: the natural
        # condition becomes -p n + mu grad_x v n = -p_in n (0 at the outlet), which Poiseuille /
        # Womersley flow satisfies exactly (the symmetric-stress traction condition does not:
        # its shear part mu (dv_z/dy + dv_y/dz) = 0 forces an end layer)
        out["end_transpose"] = -mu_f * dot(dot(grad_x(v).T, nanson), w) * (dm.ds_in + dm.ds_out)
    elif end_bc == "do-nothing-ref":
        # the same term on the reference configuration (no ALE geometry: its quadratic part is zero;
        # the first order is the same as 'do-nothing')
        out["end_transpose"] = -mu_f * dot(dot(ufl.grad(v).T, dm.n_y), w) * (dm.ds_in + dm.ds_out)
    elif end_bc != "traction":
        raise ValueError(end_bc)
    return out, tau_M


def make_solver(case, num, end_bc="traction"):
    """A PerturbationSolver whose residual is the sum of fluid_pieces (+ solid + mesh): the same
    as alefsi's for end_bc='traction' (checked: same <w2> to round-off), the do-nothing end
    condition for end_bc='do-nothing'."""
    import dolfin
    import ufl

    from alefsi.fem.forms import Kinematics, Material, Measures, mesh_residual, solid_residual
    from alefsi.perturbation.solver import PerturbationSolver

    class _S(PerturbationSolver):
        def _forms(self, case_):
            self.mat, dm = Material.of(case_, self.num), Measures.of(self.cm)
            v, p, uhat = ufl.split(self.w)
            dvdt, _, vhat = ufl.split(self.wdot)
            w, q, w_m = dolfin.TestFunctions(self.M)
            pieces, self.tau_M = fluid_pieces(Kinematics(uhat), self.mat, dm, v, p, dvdt, vhat, w, q,
                                              self.p_in, dolfin.Constant(self.num.dt), end_bc=end_bc)
            if not self.num.backflow:
                pieces.pop("backflow")
            pieces["solid"] = solid_residual(self.mat, dm, uhat, dvdt, w)
            pieces["mesh"] = mesh_residual(dm, uhat, w_m)
            self.pieces_ufl = pieces
            R = sum(pieces.values())
            self.R = dolfin.Form(R, form_compiler_parameters=self.fcp)
            self._inflow_form = dolfin.derivative(dolfin.dot(v, -dm.n_y) * dm.ds_in, self.w)
            self.R_parts = {k: dolfin.Form(f, form_compiler_parameters=self.fcp) for k, f in pieces.items()}
            self._backflow_form = dolfin.Form(pieces.get("backflow", 0 * pieces["lsic"]),
                                              form_compiler_parameters=self.fcp)
            self.A_form = dolfin.Form(dolfin.derivative(R, self.w), form_compiler_parameters=self.fcp)
            self.B_form = dolfin.Form(dolfin.derivative(R, self.wdot), form_compiler_parameters=self.fcp)
    return _S(case, num)


class Split:
    """A solved PerturbationSolver plus the per-piece mean parts."""

    def __init__(self, case, num, end_bc="traction"):
        self.case, self.num = case, num
        self.S = S = make_solver(case, num, end_bc)
        self.pert = S.solve()
        self.smp = S.sampler
        self.pieces = S.R_parts

    def profile(self, x):
        """(<P>/beta at the stations, <q>/beta at inlet and outlet) of a mean dof vector x."""
        c = self.case
        q_scale = c.p0 * c.h0 ** 3 / (c.length * c.mu_f)
        P = self.smp.pressure(x) / (c.p0 * c.beta)
        qi, qo = self.smp.flow_rates(x) / (q_scale * c.beta)
        return P, qi, qo

    def parts(self):
        S = self.S
        lu = S.mean_lu                          # the mean operator's factors, kept by solve()
        out = {}
        for name, form in self.pieces.items():
            R2 = S.mean_forcing(self.pert.w1, form)
            out[name] = lu.solve(-(S._keep @ R2))
        return out


def theory_P1(case, Z):
    import theory
    th = theory.for_case(case.groups, Z=np.asarray(Z))
    return th["P1"], th["Q1"]


def main(argv) -> int:
    import json
    import time
    from pathlib import Path
    bf = (argv[0] if argv else "nobackflow") == "backflow"
    over = dict(nz=int(argv[1]), ny_fluid=int(argv[2])) if len(argv) > 2 else {}
    end_bc = argv[3] if len(argv) > 3 else "traction"
    case = device_case()
    num = preset("fast", backflow=bf, **over)
    t0 = time.time()
    sp_ = Split(case, num, end_bc)
    parts = sp_.parts()
    Z = sp_.smp.Z
    Pth, Qth = theory_P1(case, Z)
    Ptot, qi, qo = sp_.profile(sp_.pert.w2)
    idx = [int(round(z * (Z.size - 1))) for z in (0, 0.05, 0.1, 0.25, 0.5, 0.75, 0.9, 0.95, 1.0)]
    print(f"device backflow={bf} end_bc={end_bc} nz={num.nz} ny_fluid={num.ny_fluid} "
          f"cells={sp_.S.cm.mesh.num_cells()} ({time.time() - t0:.1f} s)")
    print("Z             " + " ".join(f"{Z[i]:8.3f}" for i in idx) + "   <q>/beta in")
    print("theory        " + " ".join(f"{Pth[i]:8.4f}" for i in idx) + f"   {Qth:.5f}")
    print("FEM total     " + " ".join(f"{Ptot[i]:8.4f}" for i in idx) + f"   {qi:.5f} {qo:.5f}")
    res = {"Z": Z.tolist(), "theory": Pth.tolist(), "Q1_theory": Qth, "total": Ptot.tolist(),
           "q_total": [qi, qo], "parts": {}}
    s = np.zeros_like(Ptot)
    for k, x in parts.items():
        P, a, b = sp_.profile(x)
        s += P
        res["parts"][k] = {"P": P.tolist(), "q": [a, b]}
        print(f"{k:14s}" + " ".join(f"{P[i]:8.4f}" for i in idx) + f"   {a:.5f}")
    print(f"max |sum of the pieces - total| = {np.max(np.abs(s - Ptot)):.2e}")
    tag = ("bf" if bf else "nb") + (f"_{num.nz}_{num.ny_fluid}" if over else "") + f"_{end_bc}"
    out = Path(__file__).resolve().parent / "results" / f"split_mean_{tag}.json"
    out.write_text(json.dumps(res))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    import sys
    sys.exit(main(sys.argv[1:]))
