"""theory: lubrication + perturbation theory of elastoinertial rectification (numpy/scipy only).

    primary(Wo, gamma, theta, vartheta, ...)    -> PrimaryResult (kappa, P0a, UY0a, UZ0a, Q0a)
    streaming(Wo, gamma, theta, vartheta, ...)  -> StreamingResult (kappa, Q1, Q1_slip, Q1_inertia, Z, P1)
    streaming_displacements(...)                -> (<U_Y>/beta, <U_Z>/beta)
    variant="paper" (default) | "published-script" (FinalPlotting.m's foundation law, see variants.py);
    streaming(..., quadrature="published"): the script's 50-station trapz/cumtrapz in Z.
    params: physical <-> dimensionless (Dimensionless, PhysicalCase, paper_physical)
    asymptotics: small/large-Wo kappa, Wo_c, gamma->0 and Wo->0 limits of <Q1>
Never imports dolfin.
"""
from . import asymptotics, params, variants, womersley
from .params import Dimensionless, PhysicalCase, paper_physical
from .primary import kappa, primary, primary_profile
from .streaming import PUBLISHED_NZ, QUADRATURES, streaming, streaming_displacements
from .variants import VARIANTS
from .womersley import f0, f1

__all__ = ["primary", "primary_profile", "streaming", "streaming_displacements", "kappa", "f0", "f1",
           "Dimensionless", "PhysicalCase", "paper_physical", "params", "womersley", "asymptotics",
           "variants", "VARIANTS", "QUADRATURES", "PUBLISHED_NZ", "for_case"]


def for_case(d: "Dimensionless", Z=None, nz=None, method: str = "exact", f1_mode: str = "steady",
             variant: str = "paper", quadrature: str = "exact"):
    """Every theory curve the simulation is compared with, for one Dimensionless case (dict of arrays).

    variant and quadrature as in streaming(); nz=None gives 201 stations (50 with quadrature='published').
    The published script's theory: variant='published-script', method='bvp', quadrature='published'.
    """
    if quadrature not in QUADRATURES:
        raise ValueError(f"quadrature must be one of {QUADRATURES} (got {quadrature!r})")
    d.require_theory()                  # nu = 0.5: not defined (theory.params.INCOMPRESSIBLE_NOTE)
    if nz is None:
        nz = PUBLISHED_NZ if quadrature == "published" else 201
    pr = primary(d.Wo, d.gamma, d.theta, d.vartheta, control=d.control, Z=Z, nz=nz,
                 uz_shear=d.uz_shear, uz_grad=d.uz_grad, variant=variant)
    st = streaming(d.Wo, d.gamma, d.theta, d.vartheta, control=d.control, method=method, Z=pr.Z,
                   variant=variant, quadrature=quadrature)
    UY1, UZ1 = streaming_displacements(d.Wo, d.theta, d.vartheta, pr.Z, st.P1, d.uz_shear, d.uz_grad,
                                       f1_mode=f1_mode, variant=variant)
    return {"Z": pr.Z, "kappa": complex(pr.kappa), "P0a": pr.P0a, "UY0a": pr.UY0a, "UZ0a": pr.UZ0a,
            "Q0a": pr.Q0a, "P1": st.P1, "Q1": float(st.Q1), "UY1": UY1, "UZ1": UZ1}
