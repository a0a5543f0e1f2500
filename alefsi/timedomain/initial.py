"""The theory's periodic primary state at t = 0 as the initial state of a run (init="theory").

Fluid: height-averaged pressure p0 Re P0a(Z), the Womersley profile of the axial velocity and the
vertical velocity of continuity (theory.womersley.profiles); interface displacement of the
foundation model (Re UY0a, Re UZ0a) extended linearly into the fluid mesh (zero at y = 0) and into
the solid (zero at the clamped top), the solid velocity i omega u; zero at the clamps.  Above
nu = 0.49 and at nu = 0.5 the theory's nu -> 1/2 limit instead: the rigid channel (`rigid_limit`).  Only the
transient of the run changes; the periodic state it converges to does not (tests/test_sim_fast.py).
"""
from __future__ import annotations

import numpy as np

import theory
from alefsi.config.validate import NU_OUTSIDE
from theory.womersley import profiles

__all__ = ["theory_fields", "set_theory_state", "set_monolithic_state"]


def rigid_limit(case) -> bool:
    """Whether init="theory" takes the theory's nu -> 1/2 limit (the rigid channel) instead of its
    state: at nu = 0.5 (no groups) and above the `poisson` rule's NU_OUTSIDE, where the foundation
    model's U_Z ~ 1/(1 - 2 nu) is far from the FEM's (at nu = 0.4999, (gamma, Wo) = (1, 2): a wall
    shift of 0.56 h0 against the FEM's ~0.01 h0; the fast time domain's first step failed from it)."""
    return case.incompressible or case.nu > NU_OUTSIDE


def theory_fields(case, coords):
    """(uz, uy, vz, vy, p) of the theory's primary state at T = 0 at reference points (N x 2)."""
    d = case.groups
    l, h0, b0, p0, beta = case.length, case.h0, case.b0, case.p0, case.beta
    tol = 1e-8 * (h0 + b0)
    z, y = coords[:, 0], coords[:, 1]
    Z = np.clip(z / l, 0.0, 1.0)
    fluid = y <= h0 + tol
    Y = np.clip(y / h0, 0.0, 1.0)
    phi, _, Phi = profiles(d.Wo, Y)
    if rigid_limit(case):
        # the theory's nu -> 1/2 limit (kappa -> 0), the rigid channel: P0a = 1 - Z and no
        # displacement at leading order (at nu = 0.5 its groups are not defined: theory.params)
        one = np.ones_like(Z, dtype=complex)
        P, dP, d2P, UY, UZ = (1.0 - Z) * one, -one, 0 * one, 0 * one, 0 * one
    else:
        pr = theory.primary(d.Wo, d.gamma, d.theta, d.vartheta, control=d.control,
                            Z=np.linspace(0, 1, 5), uz_shear=d.uz_shear, uz_grad=d.uz_grad).profile
        dP, d2P, P = pr.dP(Z), pr.d2P(Z), pr.P(Z)
        UY, UZ = pr.UY(Z), pr.UZ(Z, d.uz_shear, d.uz_grad)
    s = np.where(fluid, Y, (h0 + b0 - y) / b0)          # linear extension of the interface
    uz, uy = s * beta * h0 * UZ.real, s * beta * h0 * UY.real
    vz = np.where(fluid, p0 * h0 ** 2 / l * np.real(phi * -dP), s * beta * h0 * np.real(1j * UZ))
    vy = np.where(fluid, p0 * h0 ** 3 / l ** 2 * np.real(Phi * d2P), s * beta * h0 * np.real(1j * UY))
    p = np.where(fluid, p0 * P.real, 0.0)
    return uz, uy, vz, vy, p


def _fill(vec, space, subs, coords, values) -> None:
    """vec[dofs of each subspace] = values[k] at those dofs' coordinates (owned dofs; dofs() are
    global indices, get_local starts at the first owned one: offset 0 in serial)."""
    x = vec.get_local()
    off = vec.local_range()[0]
    for sub, k in subs:
        dofs = np.asarray(sub.dofmap().dofs()) - off
        x[dofs] = values(coords[dofs])[k]
    vec.set_local(x)
    vec.apply("insert")


def set_theory_state(solver) -> str:
    """Set the solver's current level (vp, uhat) to the theory state; Dirichlet values enforced (the
    mesh's: uhat = 0 where the channel problem holds it, ChannelProblem.mesh_at_rest).  Returns what
    was set (for the log)."""
    case, W, Vm = solver.case, solver.W, solver.Vm
    values = lambda X: theory_fields(case, X)
    X = W.tabulate_dof_coordinates().reshape(-1, 2)
    _fill(solver.vp.vector(), W, ((W.sub(0).sub(0), 2), (W.sub(0).sub(1), 3), (W.sub(1), 4)), X, values)
    Xm = Vm.tabulate_dof_coordinates().reshape(-1, 2)
    _fill(solver.uhat.vector(), Vm, ((Vm.sub(0), 0), (Vm.sub(1), 1)), Xm, values)
    for bc in solver.channel.mesh_at_rest(solver.layout):
        bc.apply(solver.uhat.vector())
    for bc in (*solver.bcs.walls, *solver.bcs.pins):     # not the inlet pressure (p_in = 0 now)
        bc.apply(solver.vp.vector())
    if rigid_limit(case):
        return (f"the theory's nu -> 1/2 limit (rigid channel, no displacement): nu = {case.nu:g} > "
                f"{NU_OUTSIDE:g}")
    return "the theory's primary state"


def set_monolithic_state(solver, x) -> None:
    """Set the solver's current level (vp, uhat) to the state x (a dof vector of the monolithic layout
    on the solver's own channel problem); Dirichlet values enforced."""
    solver.levels.assign(solver.channel.monolithic_fields(x))
    for bc in (*solver.bcs.walls, *solver.bcs.pins):     # not the inlet pressure (p_in = 0 now)
        bc.apply(solver.vp.vector())
