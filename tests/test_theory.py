"""Theory port: exact limits, internal consistency of the ODEs, asymptotics, and method agreement.

Expected values come from the paper's formulas or from independent computations (finite differences,
direct evaluation of the unstabilised textbook expressions), never from the code under test.
"""
import numpy as np
import pytest

import theory
from theory import asymptotics as A
from theory import params, womersley
from theory.primary import int_P0conj_dP0, primary_profile

TH, VTH = 0.0028, 0.0051          # the paper's figure parameters (gamma = 0.75 geometry)


def fd(f, Z, h=1e-5):
    return (f(Z + h) - f(Z - h)) / (2 * h)


def fd2(f, Z, h=1e-4):
    return (f(Z + h) - 2 * f(Z) + f(Z - h)) / h ** 2


# --------------------------------------------------------------------------- parameters
def test_paper_case_dimensionless_numbers():
    for Wo, g in [(1, 0.5), (2, 1.0), (3, 1.5)]:
        d = params.paper_physical(Wo, g).dimensionless()
        assert d.Wo == pytest.approx(Wo, rel=1e-4)
        assert d.gamma == pytest.approx(g, rel=2e-3)
        assert d.beta == pytest.approx(0.0034, rel=0.01)
        assert d.theta_hat == pytest.approx(2.18, abs=0.005)
        assert d.vartheta_hat == pytest.approx(4.0, abs=1e-12)
    eps = params.paper_eps(np.array([0.5, 0.75, 1.0, 1.5]))
    np.testing.assert_allclose(eps, [0.0439, 0.0358, 0.0310, 0.0253], atol=6e-5)
    th, vth = params.paper_foundation(0.75)
    assert th == pytest.approx(TH, abs=5e-5) and vth == pytest.approx(VTH, abs=5e-5)


def test_compliances_definitions():
    nu, b0, G = 0.45, 2.0, 3.0
    CW, CI, CH = params.compliances(nu, b0, G)
    assert CW == pytest.approx(0.1 / 1.1 * b0 / G)
    assert CI == pytest.approx(2 * 0.45 * 0.2 / (3 * 0.55 ** 2) * b0 / G)
    assert CH == pytest.approx(0.2 / 0.55 * b0 / G)
    th, vth = params.foundation_hats(nu)
    assert th == pytest.approx(CI / CW) and vth == pytest.approx(CH / CW)


@pytest.mark.parametrize("kw,name", [
    (dict(nu=0.5), "nu"), (dict(nu=-0.1), "nu"), (dict(Wo=0.0), "Wo"), (dict(gamma=-1.0), "gamma"),
    (dict(beta=0.0), "beta"), (dict(eps_f=1.0), "eps_f"), (dict(eps_s=1.5), "eps_s")])
def test_bad_inputs_name_the_parameter(kw, name):
    base = dict(Wo=1.0, gamma=1.0, beta=0.003, nu=0.45, eps_f=0.03, eps_s=0.03)
    base.update(kw)
    with pytest.raises(ValueError, match=name):
        params.Dimensionless(**base)


def test_bad_theory_inputs():
    with pytest.raises(ValueError, match="Wo"):
        theory.streaming(-1.0, 1.0, TH, VTH)
    with pytest.raises(ValueError, match="gamma"):
        theory.primary(1.0, 0.0, TH, VTH)
    with pytest.raises(ValueError, match="method"):
        theory.streaming(1.0, 1.0, TH, VTH, method="magic")
    with pytest.raises(ValueError, match="control"):
        theory.streaming(1.0, 1.0, TH, VTH, control="both")


# --------------------------------------------------------------------------- Womersley profile
def test_f0_f1_limits_and_direct_formulas():
    assert womersley.f0(1e-4) == pytest.approx(1 / 12, rel=1e-8)
    assert womersley.f1(1e-4) == pytest.approx(-0.5, rel=1e-8)
    Wo = np.array([0.7, 1.0, 2.0, 3.0, 6.0])        # direct textbook formulas (moderate Wo, no overflow)
    a = np.exp(1j * 3 * np.pi / 4) * Wo / 2
    f0_direct = (1 - np.tan(a) / a) / (1j * Wo ** 2)
    f1_direct = np.exp(1j * np.pi / 4) / Wo * np.tan(a)
    np.testing.assert_allclose(womersley.f0(Wo), f0_direct, rtol=1e-12)
    np.testing.assert_allclose(womersley.f1(Wo), f1_direct, rtol=1e-12)
    # continuity across the series/closed-form switch
    e = 1e-9
    W = np.array([womersley.WO_SERIES - e, womersley.WO_SERIES + e])
    assert abs(np.diff(womersley.f0(W))[0]) < 1e-9 and abs(np.diff(womersley.f1(W))[0]) < 1e-9


@pytest.mark.parametrize("Wo", [0.3, 2.0, 8.0])
def test_profile_solves_momentum_equation(Wo):
    """i Wo^2 phi = 1 + phi'', phi(0) = phi(1) = 0, Phi' = phi, phi' consistent (finite differences)."""
    Y = np.linspace(0, 1, 4001)
    h = Y[1] - Y[0]
    phi, dphi, Phi = womersley.profiles(np.asarray(Wo), Y)
    d2 = (phi[2:] - 2 * phi[1:-1] + phi[:-2]) / h ** 2
    scale = np.max(np.abs(phi)) * max(Wo ** 2, 1)
    assert np.max(np.abs(1j * Wo ** 2 * phi[1:-1] - 1 - d2)) < 1e-4 * max(1, Wo ** 2)
    assert abs(phi[0]) < 1e-14 and abs(phi[-1]) < 1e-14
    assert np.max(np.abs(np.gradient(Phi, h, edge_order=2) - phi)) < 1e-5 * scale
    assert np.max(np.abs(np.gradient(phi, h, edge_order=2) - dphi)) < 1e-4 * np.max(np.abs(dphi))


def test_large_Wo_no_overflow():
    Wo = np.array([50.0, 500.0, 5e4])
    for arr in (womersley.f0(Wo), womersley.f1(Wo), womersley.inertia_moment(Wo)):
        assert np.all(np.isfinite(arr))
    # tan(i^{3/2} Wo/2) -> i: f1 -> i^{3/2}/Wo, f0 -> 1/(i Wo^2)
    np.testing.assert_allclose(womersley.f1(Wo), np.exp(3j * np.pi / 4) / Wo, rtol=1e-3)
    np.testing.assert_allclose(womersley.f0(Wo), 1 / (1j * Wo ** 2), rtol=0.06)


def test_parabolic_moment_is_minus_3_over_35():
    """The Y-moment of the parabolic profile of Appendix A equals -3|v0|^2/35 (checks the separation)."""
    Y, W = womersley.y_quadrature(1.0)
    phi, Phi, dphi = 4 * Y * (1 - Y), 2 * Y ** 2 - 4 * Y ** 3 / 3, 4 - 8 * Y
    S = np.sum(W * Y * (1 - Y) / 2 * (Phi * dphi - phi ** 2))
    assert S == pytest.approx(-3 / 35, rel=1e-13)


# --------------------------------------------------------------------------- primary
def test_P0a_tends_to_linear_as_kappa_to_zero():
    Z = np.linspace(0, 1, 11)
    r = theory.primary(1.0, 1e-8, TH, VTH, Z=Z)
    assert abs(r.kappa) < 1e-3
    np.testing.assert_allclose(r.P0a, 1 - Z, atol=1e-7)


@pytest.mark.parametrize("control", ["pressure", "flow"])
@pytest.mark.parametrize("Wo,g", [(1.0, 0.5), (3.0, 1.5), (20.0, 0.75)])
def test_primary_satisfies_the_O1_problem(control, Wo, g):
    """Combined foundation (eq:U0_pde_a), continuity (eq:Q0_pde_a) and BCs, by finite differences."""
    pr = primary_profile(Wo, g, TH, VTH, control)
    Z = np.linspace(0.05, 0.95, 19)
    P, UY, Q = pr.P, pr.UY, pr.Q
    Tw = lambda z: pr.f1 * (-pr.dP(z))                     # wall shear (eq:dVz0dYat1)
    lhs = TH * fd2(P, Z) + VTH * fd(Tw, Z) + UY(Z)         # = P0a
    scale = np.max(np.abs(P(Z)))
    np.testing.assert_allclose(lhs, P(Z), atol=2e-5 * scale * max(1, abs(pr.kappa) ** 2))
    np.testing.assert_allclose(fd(Q, Z) + 1j * g * UY(Z), 0, atol=2e-6 * max(1, abs(pr.kappa)) ** 3 * scale)
    np.testing.assert_allclose(fd(P, Z), pr.dP(Z), rtol=1e-6, atol=1e-9)
    assert abs(pr.P(np.array([1.0]))[0]) < 1e-14
    if control == "pressure":
        assert pr.P(np.array([0.0]))[0] == pytest.approx(1.0, abs=1e-13)
    else:
        assert pr.dP(np.array([0.0]))[0] == pytest.approx(-1 / pr.f0, rel=1e-12)
    # VY0a at the wall equals the wall velocity i gamma UY0a (kinematic condition)
    VY1 = pr.VY(np.array([1.0]), Z)[0]
    np.testing.assert_allclose(VY1, 1j * g * UY(Z), rtol=1e-12)


def test_UZ0a_formula():
    d = params.Dimensionless(Wo=2.0, gamma=1.0, beta=0.0034, nu=0.45, eps_f=0.031, eps_s=0.031)
    r = theory.primary(d.Wo, d.gamma, d.theta, d.vartheta, uz_shear=d.uz_shear, uz_grad=d.uz_grad, nz=5)
    # eq:combined_foundation_Z: U_Z = -(eps_s h0/(C_W G) Tw + eps_s vth_hat dP/dZ), Tw = f1 (-dP/dZ)
    expected = -(d.eps_s * d.h0_over_CWG * r.f1 * (-r.dP0a) + d.eps_s * d.vartheta_hat * r.dP0a)
    np.testing.assert_allclose(r.UZ0a, expected, rtol=1e-13)
    assert d.h0_over_CWG == pytest.approx(11.0)


def test_large_kappa_no_overflow():
    r = theory.primary(1e5, 1.0, 1e-8, 0.0, nz=11)     # |kappa| ~ 1e4
    assert np.all(np.isfinite(r.P0a)) and np.all(np.isfinite(r.UY0a))
    assert abs(r.P0a[0] - 1) < 1e-12 and np.all(np.abs(r.P0a[2:]) < 1e-100)


# --------------------------------------------------------------------------- streaming
def test_Q1_one_sixteenth_and_P1_parabola_as_gamma_to_zero():
    r = theory.streaming(1e-3, 1e-6, TH, VTH, nz=21)
    assert r.Q1 == pytest.approx(1 / 16, rel=1e-6)
    np.testing.assert_allclose(r.P1, 12 * r.Z * (1 - r.Z) * r.Q1, atol=1e-6)
    r = theory.streaming(2.5, 1e-6, TH, VTH, nz=21)        # gamma -> 0 at finite Wo: same shape
    np.testing.assert_allclose(r.P1, 12 * r.Z * (1 - r.Z) * r.Q1, atol=1e-5 * abs(r.Q1))


def test_Q1_low_frequency_gamma_squared_coefficient():
    """<Q1> ~ (1/16){1 - [12(2th+vth) + 36(2th+vth)^2] gamma^2} as Wo -> 0 (Appendix A)."""
    a = 2 * TH + VTH
    expected = 12 * a + 36 * a ** 2
    coef = [(1 - 16 * theory.streaming(1e-4, g, TH, VTH, Z=[0, 1]).Q1) / g ** 2 for g in (0.02, 0.01)]
    richardson = (4 * coef[1] - coef[0]) / 3                 # remove the O(gamma^2) correction
    assert richardson == pytest.approx(expected, rel=1e-4)
    q = theory.streaming(1e-4, 0.01, TH, VTH, Z=[0, 1]).Q1
    assert abs(q - A.Q1_Wo0(0.01, TH, VTH)) < 1e-7          # the remainder is O(gamma^4)


def test_Wo4_coefficients():
    """Appendix A's approximation gives 31/2100; the exact profile gives a different coefficient."""
    assert A.Q1_Wo4_coefficient(approx=True) == pytest.approx(31 / 2100, rel=1e-7)
    c_exact = A.Q1_Wo4_coefficient(approx=False)
    assert c_exact == pytest.approx(0.0148942, rel=1e-5)      # measured; stated in README
    # the streaming() path with tiny gamma reproduces the gamma -> 0 closed form
    W = np.array([0.3, 1.0, 2.0])
    np.testing.assert_allclose(theory.streaming(W, 1e-7, TH, VTH, Z=[0, 1]).Q1, A.Q1_gamma0(W), rtol=1e-5)


@pytest.mark.parametrize("Wo,g", [(1.0, 0.5), (2.0, 1.0), (3.0, 1.5), (3.0, 0.75), (6.0, 0.75), (10.0, 1.0)])
def test_bvp_equals_exact(Wo, g):
    th, vth = params.paper_foundation(g)
    kw = dict(Z=np.linspace(0, 1, 6))
    ex = theory.streaming(Wo, g, th, vth, method="exact", **kw)
    bv = theory.streaming(Wo, g, th, vth, method="bvp", **kw)
    assert abs(ex.Q1 - bv.Q1) <= 1e-6
    assert abs(np.max(np.abs(ex.P1)) - np.max(np.abs(bv.P1))) <= 1e-6
    assert abs(ex.Q1_slip - bv.Q1_slip) < 1e-12         # same slip term (closed form vs Gauss in Z)


def test_closed_form_integral_of_conj_P0_dP0():
    """eq:int_P0as_dP0aDz against the Z quadrature used by streaming()."""
    pr = primary_profile(3.0, 1.5, TH, VTH)
    Z = np.linspace(0, 1, 2001)
    f = np.conj(pr.P(Z)) * pr.dP(Z)
    num = np.concatenate([[0], np.cumsum((f[1:] + f[:-1]) / 2 * np.diff(Z))])
    np.testing.assert_allclose(int_P0conj_dP0(pr.kappa, Z), num, atol=2e-6)


@pytest.mark.parametrize("control", ["pressure", "flow"])
def test_closed_form_Z_integrals_equal_quadrature(control):
    """The closed-form Z integration (exact method) equals composite Gauss quadrature to round-off."""
    from theory.streaming import _cumulative_closed, _cumulative_quadrature
    W, G = np.meshgrid([0.2, 1.0, 3.0, 12.0], [0.5, 1.5], indexing="ij")
    pr = primary_profile(W, G, TH, VTH, control)
    edges = np.linspace(0, 1, 41)
    for a, b in zip(_cumulative_closed(pr, edges, "exact"), _cumulative_quadrature(pr, edges, "exact")):
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-12 * np.max(np.abs(b)))


def test_flow_control_streaming():
    r = theory.streaming(2.0, 1.0, TH, VTH, control="flow", nz=401)
    assert r.Q1 == 0.0
    assert abs(r.P1[-1]) < 1e-14
    pr = r.primary
    assert pr.dP(np.array([0.0]))[0] == pytest.approx(-1 / pr.f0, rel=1e-12)
    # -12 int_Z^1 g dZ: derivative of P1 is 12 g (finite-difference check of the sign convention)
    dP1 = np.gradient(r.P1, r.Z, edge_order=2)
    Zq = r.Z[5:-5]
    from theory.streaming import _inertia_density_moment, _slip_density
    g = _slip_density(pr, Zq) + _inertia_density_moment(pr, Zq, womersley.inertia_moment(pr.Wo))
    np.testing.assert_allclose(dP1[5:-5], 12 * g, rtol=2e-3, atol=1e-4)


def test_vectorised_matches_scalar():
    Wo = np.array([0.5, 1.0, 3.0])
    g = np.array([0.5, 1.5])
    W, G = np.meshgrid(Wo, g, indexing="ij")
    r = theory.streaming(W, G, TH, VTH, Z=[0, 1])
    for i in range(3):
        for j in range(2):
            assert r.Q1[i, j] == pytest.approx(theory.streaming(Wo[i], g[j], TH, VTH, Z=[0, 1]).Q1, rel=1e-12)


def test_streaming_displacements_winkler_limit():
    """With theta = vartheta = 0 and no U_Z coefficients, <U_Y>/beta = <P1>."""
    r = theory.streaming(2.0, 1.0, TH, VTH, nz=101)
    UY1, UZ1 = theory.streaming_displacements(2.0, 0.0, 0.0, r.Z, r.P1, 0.0, 0.0)
    np.testing.assert_allclose(UY1, r.P1)
    np.testing.assert_allclose(UZ1, 0.0)
    UY1, UZ1 = theory.streaming_displacements(2.0, TH, VTH, r.Z, r.P1, 0.3, 0.12)
    d2 = np.gradient(np.gradient(r.P1, r.Z), r.Z)
    np.testing.assert_allclose(UY1[5:-5], (r.P1 - (TH + VTH / 2) * d2)[5:-5], rtol=1e-3, atol=1e-5)


# --------------------------------------------------------------------------- asymptotics
def test_kappa_small_Wo_error_scales_as_Wo4():
    e = [abs(A.kappa_small_Wo(W, 1.0, TH, VTH) / theory.kappa(W, 1.0, TH, VTH) - 1) for W in (0.2, 0.1)]
    assert e[0] < 1e-5 and 12 < e[0] / e[1] < 20            # O(Wo^4): ratio 16


@pytest.mark.parametrize("th,vth", [(TH, VTH), (0.0, 0.0)])
def test_kappa_large_Wo_error_scales_as_Wo3(th, vth):
    e = [abs(A.kappa_large_Wo(W, 1.0, th, vth) / theory.kappa(W, 1.0, th, vth) - 1) for W in (1e3, 2e3)]
    assert e[0] < 1e-5 and 6 < e[0] / e[1] < 10             # O(Wo^-3): ratio 8


@pytest.mark.parametrize("g", [0.25, 0.5, 0.75, 1.0])
def test_Wo_c_within_5_percent_of_peak(g):
    Wo = np.linspace(2, 80, 78001)
    k = theory.kappa(Wo, g, TH, VTH)
    peak = Wo[np.argmax(k.real)]
    assert abs(A.Wo_c(g, TH, VTH) / peak - 1) < 0.05


# --------------------------------------------------------------------------- tension appendix
@pytest.mark.parametrize("control", ["pressure", "flow"])
def test_tension_solution_boundary_conditions_and_odes(control):
    T, Wo, g = 1e-3, 1.0, 0.5
    pr = primary_profile(Wo, g, TH, VTH, control, tension=T)
    z0, z1 = np.array([0.0]), np.array([1.0])
    assert abs(pr.UY(z0)[0]) < 1e-12 and abs(pr.UY(z1)[0]) < 1e-12        # clamped
    assert abs(pr.P(z1)[0]) < 1e-12
    if control == "pressure":
        assert pr.P(z0)[0] == pytest.approx(1.0, abs=1e-12)
    else:
        assert pr.dP(z0)[0] == pytest.approx(-1 / pr.f0, rel=1e-10)
    Z = np.linspace(0.1, 0.9, 9)
    # eq:Pa0_ode_CV_tension and eq:Ua0_ode_CV_tension by finite differences
    r1 = (TH - VTH * pr.f1) * fd2(pr.P, Z) - T * fd2(pr.UY, Z) + pr.UY(Z) - pr.P(Z)
    r2 = -pr.f0 * fd2(pr.P, Z) + 1j * g * pr.UY(Z)
    assert np.max(np.abs(r1)) < 1e-4 and np.max(np.abs(r2)) < 1e-5


def test_tension_to_zero_recovers_plain_pressure():
    Z = np.linspace(0, 1, 51)
    plain = theory.primary(1.0, 0.5, TH, VTH, Z=Z).P0a
    ten = theory.primary(1.0, 0.5, TH, VTH, Z=Z, tension=1e-6).P0a
    np.testing.assert_allclose(ten, plain, atol=5e-3)
    st = theory.streaming(1.0, 0.5, TH, VTH, tension=1e-4, nz=11)
    assert np.all(np.isfinite(st.P1)) and abs(st.P1[0]) < 1e-14
