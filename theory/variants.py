"""Theory variants: the paper's equations and the published MATLAB script's (FinalPlotting.m).

Both share every formula except the combined-foundation coefficient of d^2P/dZ^2 in U_Y:
    paper            (eq:combined_foundation_Y with T_w = f1 (-dP/dZ)):  theta - vartheta f1,
    published-script (U0 = P0 - theta P0'' in FinalPlotting.m):         theta.
That coefficient enters kappa (eq:Pa0_soln), the tension quadratic (eq:Pa0_ode_CV_tension_2) and
<U_Y>/beta (eq:combined_foundation_avg).  U_Z (eq:UZa0_soln, eq:combined_foundation_avg) is the
paper's formula under both variants: the script computes no U_Z theory curve.
"""
from __future__ import annotations

import numpy as np

__all__ = ["VARIANTS", "check_variant", "foundation_coefficient"]

VARIANTS = ("paper", "published-script")


def check_variant(variant: str) -> None:
    """Raise ValueError naming `variant` unless it is one of VARIANTS."""
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {VARIANTS} (got {variant!r})")


def foundation_coefficient(theta, vartheta, f1, variant: str = "paper"):
    """Coefficient of d^2P/dZ^2 in U_Y = P - (coefficient) d^2P/dZ^2.

    theta - vartheta f1 (variant='paper') or theta (variant='published-script'), broadcast against f1.
    """
    check_variant(variant)
    theta = np.asarray(theta)
    if variant == "published-script":
        return theta + 0.0 * np.asarray(f1)          # broadcast like the paper's expression
    return theta - np.asarray(vartheta) * np.asarray(f1)
