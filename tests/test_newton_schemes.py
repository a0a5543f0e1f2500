"""Reused-LU modified Newton gives the full-Newton root; time-scheme coefficient sets are consistent."""
import math

import numpy as np
import pytest

from alefsi.config.numerics import choices
from alefsi.fem.forms import SOLID_LAWS
from alefsi.timedomain.schemes import SCHEMES, TimeScheme


def test_scheme_orders_on_an_ode():
    """u' = -u integrated with each scheme (exact start-up values): observed order = declared order."""
    for name, sch in SCHEMES.items():
        errs = []
        for n in (40, 80):
            dt = 1.0 / n
            u_prev, u = math.exp(dt), 1.0           # u(-dt), u(0)
            for k in range(1, n + 1):
                a0, a1, a2 = sch.a                  # exact history: no start-up step needed here
                u_new = -(a1 * u + a2 * u_prev) / (a0 + dt)
                u_prev, u = u, u_new
            errs.append(abs(u - math.exp(-1.0)))
        order = math.log2(errs[0] / errs[1])
        assert abs(order - sch.order) < 0.1, (name, order)


def test_scheme_validation():
    with pytest.raises(ValueError, match="sum to 0"):
        TimeScheme("bad", (1.0, -0.9, 0.0), 1)
    assert SCHEMES["bdf2"].coefficients(1) == SCHEMES["be"].a
    assert SCHEMES["bdf2"].coefficients(2) == (1.5, -2.0, 0.5)


def test_every_choice_of_numerics_has_its_implementation():
    """Numerics declares the choices once; the schemes and solid laws implement exactly those (no
    second check anywhere: a choice without an implementation fails here)."""
    assert set(SCHEMES) == set(choices("scheme"))
    assert set(SOLID_LAWS) == set(choices("solid"))


def test_reused_lu_newton_matches_full_newton():
    dolfin = pytest.importorskip("dolfin")
    import ufl

    from alefsi.timedomain.newton import NewtonError, ReusedLUNewton
    dolfin.set_log_level(dolfin.LogLevel.WARNING)
    mesh = dolfin.UnitSquareMesh(24, 24)
    V = dolfin.FunctionSpace(mesh, "CG", 1)
    u, v = dolfin.Function(V), dolfin.TestFunction(V)
    f = dolfin.Constant(1.0)
    F = (1 + 0.3 * u ** 2) * ufl.inner(ufl.grad(u), ufl.grad(v)) * ufl.dx - f * v * ufl.dx
    bc = dolfin.DirichletBC(V, dolfin.Constant(0.0), "on_boundary")
    s = ReusedLUNewton(F, dolfin.derivative(F, u), u, [bc], rtol=1e-12, atol=1e-14)
    for fk in (1.0, 1.5, 2.0):                       # three "time steps" with one operator
        f.assign(fk)
        its = s.solve()
        assert its >= 1
        u2 = dolfin.Function(V)
        F2 = ufl.replace(F, {u: u2})
        dolfin.solve(F2 == 0, u2, bc, J=dolfin.derivative(F2, u2),
                     solver_parameters={"newton_solver": {"relative_tolerance": 1e-13,
                                                          "absolute_tolerance": 1e-15}})
        assert np.max(np.abs(u.vector().get_local() - u2.vector().get_local())) < 1e-10
    assert s.factorizations < s.n_iterations         # factors were reused
    s2 = ReusedLUNewton(F, dolfin.derivative(F, u), u, [bc], rtol=1e-300, atol=0.0, max_iter=2)
    f.assign(10.0)
    with pytest.raises(NewtonError, match="no convergence"):
        s2.solve()


def test_both_newtons_share_one_interface_and_one_answer():
    """DolfinNewton and ReusedLUNewton through the Newton interface: the same root, residual() at
    it below the tolerance, probe() never raises, failures are NewtonError with the reason."""
    dolfin = pytest.importorskip("dolfin")
    import ufl

    from alefsi.timedomain.newton import DolfinNewton, Newton, NewtonError, ReusedLUNewton
    dolfin.set_log_level(dolfin.LogLevel.ERROR)
    mesh = dolfin.UnitSquareMesh(16, 16)
    V = dolfin.FunctionSpace(mesh, "CG", 1)
    roots = []
    for cls in (DolfinNewton, ReusedLUNewton):
        u, v = dolfin.Function(V), dolfin.TestFunction(V)
        F = (1 + u ** 2) * ufl.inner(ufl.grad(u), ufl.grad(v)) * ufl.dx - 4.0 * v * ufl.dx
        bc = dolfin.DirichletBC(V, dolfin.Constant(0.0), "on_boundary")
        kw = {"max_iter": 30} if cls is ReusedLUNewton else {"max_iter": 30, "linear_solver": "default"}
        s = cls(F, dolfin.derivative(F, u), u, [bc], {}, rtol=1e-12, atol=1e-13, **kw)
        assert isinstance(s, Newton)
        r0 = s.residual()
        assert s.solve() >= 2 and s.residual() <= max(1e-13, 1e-12 * r0) * 1.0001
        roots.append(u.vector().get_local().copy())
        u.vector().zero()
        s.probe(1)                                   # one iteration, tolerances ignored, no error
        assert 0 < s.residual() < r0
        bad = cls(F, dolfin.derivative(F, u), u, [bc], {}, rtol=1e-300, atol=0.0,
                  **{**kw, "max_iter": 1})
        u.vector().zero()
        with pytest.raises(NewtonError):
            bad.solve()
    assert np.max(np.abs(roots[0] - roots[1])) < 1e-10
