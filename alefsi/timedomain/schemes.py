"""Time schemes as coefficient sets: du/dt at t_{n+1} ~ (a0 u^{n+1} + a1 u^n + a2 u^{n-1}) / dt.

The same coefficients are used for every time derivative of the model, so the scheme is consistent
for the fluid acceleration dv/dt|_y, the mesh velocity vhat = duhat/dt|_y and the solid's kinematic
relation v = du_s/dt|_X, which gives  u_s^{n+1} = (dt v^{n+1} - a1 u^n - a2 u^{n-1}) / a0
(backward Euler: u_s = u^n + dt v, the paper's update).
BDF2 starts with one backward-Euler step (its second history level does not exist yet).
No dolfin import here.
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["TimeScheme", "SCHEMES", "time_derivative", "solid_displacement"]


@dataclass(frozen=True)
class TimeScheme:
    name: str
    a: tuple            # (a0, a1, a2)
    order: int
    startup: str = ""   # scheme used for the first step(s), "" for none

    def __post_init__(self):
        a0, a1, a2 = self.a
        if abs(a0 + a1 + a2) > 1e-14:
            raise ValueError(f"{self.name}: coefficients must sum to 0 (consistency), got {self.a}")
        if abs(-a1 - 2 * a2 - 1.0) > 1e-14:
            raise ValueError(f"{self.name}: first-order condition a1 + 2 a2 = -1 violated, got {self.a}")

    def coefficients(self, step: int) -> tuple:
        """(a0, a1, a2) for step number `step` (1-based)."""
        if step == 1 and self.startup:
            return SCHEMES[self.startup].a
        return self.a


SCHEMES = {
    "be": TimeScheme("be", (1.0, -1.0, 0.0), 1),
    "bdf2": TimeScheme("bdf2", (1.5, -2.0, 0.5), 2, startup="be"),
}


def time_derivative(a, dt, f, f_n, f_nm1):
    """df/dt at t_{n+1} ~ (a0 f^{n+1} + a1 f^n + a2 f^{n-1}) / dt  (UFL expressions or arrays)."""
    a0, a1, a2 = a
    return (a0 * f + a1 * f_n + a2 * f_nm1) / dt


def solid_displacement(a, dt, v, u_n, u_nm1):
    """u_s^{n+1} from the kinematic relation v = du_s/dt|_X discretised with the same coefficients:
    u_s = (dt v - a1 u^n - a2 u^{n-1}) / a0 (backward Euler: u^n + dt v, the paper's update).

    The one place of this formula: the solid residual (UFL) and the mesh-motion Dirichlet data
    (numpy arrays of dof values) both use it."""
    a0, a1, a2 = a
    return (dt * v - a1 * u_n - a2 * u_nm1) / a0
