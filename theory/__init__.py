"""theory: lubrication + perturbation theory of elastoinertial rectification (numpy/scipy only).

    primary(Wo, gamma, theta, vartheta, ...)    -> PrimaryResult (kappa, P0a, UY0a, UZ0a, Q0a)
    streaming(Wo, gamma, theta, vartheta, ...)  -> StreamingResult (kappa, Q1, Q1_slip, Q1_inertia, Z, P1)
    streaming_displacements(...)                -> (<U_Y>/beta, <U_Z>/beta)
    params: physical <-> dimensionless (Dimensionless, PhysicalCase, paper_physical)
    asymptotics: small/large-Wo kappa, Wo_c, gamma->0 and Wo->0 limits of <Q1>
Never imports dolfin.
"""
from . import asymptotics, params, womersley
from .params import Dimensionless, PhysicalCase, paper_physical
from .primary import kappa, primary, primary_profile
from .streaming import streaming, streaming_displacements
from .womersley import f0, f1

__all__ = ["primary", "primary_profile", "streaming", "streaming_displacements", "kappa", "f0", "f1",
           "Dimensionless", "PhysicalCase", "paper_physical", "params", "womersley", "asymptotics",
           "for_case"]


def for_case(d: "Dimensionless", Z=None, nz: int = 201, method: str = "exact", f1_mode: str = "steady"):
    """Every theory curve the simulation is compared with, for one Dimensionless case (dict of arrays)."""
    pr = primary(d.Wo, d.gamma, d.theta, d.vartheta, control=d.control, Z=Z, nz=nz,
                 uz_shear=d.uz_shear, uz_grad=d.uz_grad)
    st = streaming(d.Wo, d.gamma, d.theta, d.vartheta, control=d.control, method=method, Z=pr.Z)
    UY1, UZ1 = streaming_displacements(d.Wo, d.theta, d.vartheta, pr.Z, st.P1, d.uz_shear, d.uz_grad,
                                       f1_mode=f1_mode)
    return {"Z": pr.Z, "kappa": complex(pr.kappa), "P0a": pr.P0a, "UY0a": pr.UY0a, "UZ0a": pr.UZ0a,
            "Q0a": pr.Q0a, "P1": st.P1, "Q1": float(st.Q1), "UY1": UY1, "UZ1": UZ1}
