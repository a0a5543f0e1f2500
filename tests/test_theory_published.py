"""Theory variants (paper vs published script FinalPlotting.m) and the published Z quadrature.

Expected values come from formulas written out here (the script's f0, kappa ratios, Appendix A's
small-Wo expansion, the Euler-Maclaurin error of the trapezoidal rule) or from finite differences of
independently evaluated curves, never from the code under test.
"""
import numpy as np
import pytest

import theory
from theory import params, womersley
from theory.primary import primary_profile

PUB = "published-script"
TH, VTH = 0.0028, 0.0051          # the paper's figure parameters (gamma = 0.75 geometry)
CASES = [(1.0, 0.5), (2.0, 1.0), (3.0, 1.5)]          # (Wo, gamma) of the paper's simulations


def fd(f, Z, h=1e-5):
    return (f(Z + h) - f(Z - h)) / (2 * h)


def fd2(f, Z, h=1e-4):
    return (f(Z + h) - 2 * f(Z) + f(Z - h)) / h ** 2


def paper_case(Wo, g):
    eps = float(params.paper_eps(g))
    return params.Dimensionless(Wo=Wo, gamma=g, beta=0.0034, nu=0.45, eps_f=eps, eps_s=eps)


# --------------------------------------------------------------------------- validation
@pytest.mark.parametrize("call", [
    lambda v: theory.kappa(1.0, 1.0, TH, VTH, variant=v),
    lambda v: theory.primary(1.0, 1.0, TH, VTH, nz=5, variant=v),
    lambda v: primary_profile(1.0, 1.0, TH, VTH, variant=v),
    lambda v: theory.streaming(1.0, 1.0, TH, VTH, Z=[0, 1], variant=v),
    lambda v: theory.streaming_displacements(1.0, TH, VTH, np.linspace(0, 1, 5), np.zeros(5), 0.3, 0.1,
                                             variant=v),
    lambda v: theory.for_case(paper_case(2.0, 1.0), nz=5, variant=v),
])
@pytest.mark.parametrize("bad", ["published", "script", "Paper", None])
def test_invalid_variant_names_the_argument(call, bad):
    with pytest.raises(ValueError, match="variant"):
        call(bad)


def test_invalid_quadrature_and_published_stations():
    with pytest.raises(ValueError, match="quadrature"):
        theory.streaming(1.0, 1.0, TH, VTH, quadrature="trapz")
    with pytest.raises(ValueError, match="quadrature"):
        theory.for_case(paper_case(2.0, 1.0), quadrature="simpson")
    with pytest.raises(ValueError, match="Z must start at 0 and end at 1"):  # stations are the nodes
        theory.streaming(1.0, 1.0, TH, VTH, Z=np.linspace(0.1, 1, 10), quadrature="published")
    r = theory.streaming(1.0, 1.0, TH, VTH, quadrature="published")
    np.testing.assert_array_equal(r.Z, np.linspace(0, 1, 50))                 # the script's zmesh
    assert (r.quadrature, r.variant) == ("published", "paper")
    c = theory.for_case(paper_case(2.0, 1.0), quadrature="published")
    assert c["Z"].size == theory.PUBLISHED_NZ == 50


# --------------------------------------------------------------------------- vartheta = 0
@pytest.mark.parametrize("quadrature", ["exact", "published"])
def test_variants_agree_without_vartheta(quadrature):
    """The variants differ only in vartheta terms: with vartheta = 0 they agree to round-off."""
    W, G = np.meshgrid([0.3, 1.0, 2.0, 3.0, 8.0], [0.5, 1.5], indexing="ij")
    k = [theory.kappa(W, G, TH, 0.0, variant=v) for v in theory.VARIANTS]
    np.testing.assert_allclose(k[1], k[0], rtol=1e-15)
    s = [theory.streaming(W, G, TH, 0.0, quadrature=quadrature, variant=v) for v in theory.VARIANTS]
    np.testing.assert_allclose(s[1].Q1, s[0].Q1, rtol=1e-13)
    np.testing.assert_allclose(s[1].P1, s[0].P1, rtol=1e-13, atol=1e-15)
    Z = s[0].Z
    for a, b in zip(*(theory.streaming_displacements(2.0, TH, 0.0, Z, s[0].P1[2, 1], 0.3, 0.1, variant=v)
                      for v in theory.VARIANTS)):
        np.testing.assert_allclose(b, a, rtol=1e-15, atol=1e-15)
    p = [theory.primary(2.0, 1.0, TH, 0.0, Z=Z, uz_shear=0.3, uz_grad=0.1, variant=v)
         for v in theory.VARIANTS]
    for name in ("P0a", "UY0a", "UZ0a", "Q0a"):
        np.testing.assert_allclose(getattr(p[1], name), getattr(p[0], name), rtol=1e-13, atol=1e-15)
    pr = [primary_profile(1.0, 0.5, TH, 0.0, tension=1e-3, variant=v) for v in theory.VARIANTS]
    np.testing.assert_allclose(pr[1].P(Z), pr[0].P(Z), rtol=1e-13, atol=1e-15)


# --------------------------------------------------------------------------- vartheta != 0: kappa
def _f0_script(Wo):
    """f0 as FinalPlotting.m writes it: (-i Wo - 2 i^{3/2} tan(i^{3/2} Wo/2))/Wo^3."""
    a = np.exp(3j * np.pi / 4) * Wo / 2
    return (-1j * Wo - 2 * np.exp(3j * np.pi / 4) * np.tan(a)) / Wo ** 3


def _f1_direct(Wo):
    return np.exp(1j * np.pi / 4) / Wo * np.tan(np.exp(3j * np.pi / 4) * Wo / 2)


@pytest.mark.parametrize("Wo,g", CASES + [(2.0, 0.75), (3.0, 0.5)])
def test_kappa_of_the_script_and_its_change(Wo, g):
    th, vth = params.paper_foundation(g)
    F0, F1 = _f0_script(Wo), _f1_direct(Wo)
    assert womersley.f0(Wo) == pytest.approx(F0, rel=1e-12)        # the script's f0 is the paper's
    ks = theory.kappa(Wo, g, th, vth, variant=PUB)
    kp = theory.kappa(Wo, g, th, vth)
    assert ks == pytest.approx(np.sqrt(1j * g / (F0 + 1j * g * th)), rel=1e-12)
    # exact ratio: (kappa_s/kappa_p)^2 = 1 - delta,  delta = i gamma vartheta f1/(f0 + i gamma theta)
    delta = 1j * g * vth * F1 / (F0 + 1j * g * th)
    assert ks / kp == pytest.approx(np.sqrt(1 - delta), rel=1e-12)
    # hence |kappa_s/kappa_p - 1| = |delta|/2 (1 + O(delta)),
    # |delta| = gamma vartheta |f1|/|f0 + i gamma theta| ~ 0.023 for the paper's geometry
    # (gamma vartheta = 4 eps^2 gamma is nearly the same for every gamma since l ~ sqrt(gamma)).
    rel = abs(ks / kp - 1)
    assert rel == pytest.approx(abs(delta) / 2, rel=abs(delta))
    assert 0.010 < rel < 0.013
    # delta is nearly imaginary (f1 ~ -1/2, f0 ~ 1/12 at small Wo): the change is mostly a rotation of
    # kappa; |kappa| changes by -Re(delta)/2 + O(|delta|^2) only (< 1.5e-3 in magnitude here)
    assert abs(delta.real) < 0.15 * abs(delta)
    assert abs(ks) / abs(kp) - 1 == pytest.approx(-delta.real / 2, abs=abs(delta) ** 2 / 2)
    assert abs(abs(ks) / abs(kp) - 1) < 1.5e-3


def test_Q1_change_at_small_Wo_matches_appendix_A():
    """Wo -> 0: <Q1> = (1/16){1 - [12(2th + vth) + 36(2th + vth)^2] gamma^2} + O(gamma^4) (Appendix A).
    The script's law is the paper's with vth = 0, so the change is
    (1/16)[12 vth + 36((2th + vth)^2 - 4th^2)] gamma^2."""
    g = 0.05
    qp = theory.streaming(1e-4, g, TH, VTH, Z=[0, 1]).Q1
    qs = theory.streaming(1e-4, g, TH, VTH, Z=[0, 1], variant=PUB).Q1
    pred = (12 * VTH + 36 * ((2 * TH + VTH) ** 2 - 4 * TH ** 2)) * g ** 2 / 16
    assert qs - qp == pytest.approx(pred, rel=0.01)           # relative remainder O(gamma^2) ~ 0.4%


@pytest.mark.parametrize("Wo,g", CASES)
def test_variants_differ_on_the_paper_cases(Wo, g):
    """Stated magnitudes (bench/theory_variants.py): <Q1> is 1.5-2.3% larger without the vartheta term."""
    d = paper_case(Wo, g)
    p, s = (theory.for_case(d, variant=v) for v in theory.VARIANTS)
    assert 0.014 < s["Q1"] / p["Q1"] - 1 < 0.025
    rms = lambda a: np.sqrt(np.mean(np.abs(a) ** 2))
    assert 3e-3 < rms(p["P0a"] - s["P0a"]) < 2e-2
    assert 1e-3 < rms(p["P1"] - s["P1"]) < 1e-2
    # same <P1> in both displacement formulas: the U_Y difference is exactly -vartheta f1 <P1>'' (f1 = -1/2)
    Z = p["Z"]
    UY_p, UZ_p = theory.streaming_displacements(Wo, d.theta, d.vartheta, Z, s["P1"], d.uz_shear, d.uz_grad)
    UY_s, UZ_s = theory.streaming_displacements(Wo, d.theta, d.vartheta, Z, s["P1"], d.uz_shear, d.uz_grad,
                                                variant=PUB)
    d2 = np.gradient(np.gradient(s["P1"], Z, edge_order=2), Z, edge_order=2)
    np.testing.assert_allclose(UY_s - UY_p, d.vartheta / 2 * d2, rtol=1e-9, atol=1e-14)
    np.testing.assert_array_equal(UZ_s, UZ_p)                      # U_Z: the paper's formula in both


# --------------------------------------------------------------------------- published-script laws
@pytest.mark.parametrize("Wo,g", CASES)
def test_script_primary_displacement_law(Wo, g):
    """UY0a = U0 = P0a - theta P0a'' (the script's combined foundation law), and continuity."""
    th, vth = params.paper_foundation(g)
    pr = primary_profile(Wo, g, th, vth, variant=PUB)
    Z = np.linspace(0.05, 0.95, 19)
    scale = np.max(np.abs(pr.P(Z))) * max(1, abs(pr.kappa) ** 2)
    np.testing.assert_allclose(pr.UY(Z), pr.P(Z) - th * fd2(pr.P, Z), atol=2e-5 * scale)
    np.testing.assert_allclose(fd(pr.Q, Z) + 1j * g * pr.UY(Z), 0, atol=2e-6 * scale * abs(pr.kappa))
    r = theory.primary(Wo, g, th, vth, Z=Z, variant=PUB)
    np.testing.assert_allclose(r.UY0a, r.P0a - th * r.profile.d2P(Z), rtol=1e-10)


def test_script_tension_law():
    """With tension the script also uses theta alone: theta P'' - T U'' + U = P (its lamda1, lamda2)."""
    T, Wo, g = 1e-3, 1.0, 0.5
    pr = primary_profile(Wo, g, TH, VTH, tension=T, variant=PUB)
    Z = np.linspace(0.1, 0.9, 9)
    r1 = TH * fd2(pr.P, Z) - T * fd2(pr.UY, Z) + pr.UY(Z) - pr.P(Z)
    assert np.max(np.abs(r1)) < 1e-6               # measured 4e-8; the paper's law would leave 1e-2
    # the script's closed-form roots:
    # lamda^2 = [f0 + i g th +/- sqrt(f0^2 - g^2 th^2 + 2i g f0 (th - 2T))]/(2 f0 T)
    F0 = _f0_script(Wo)
    disc = np.sqrt(F0 ** 2 - g ** 2 * TH ** 2 + 2j * g * F0 * (TH - 2 * T))
    roots = sorted([(F0 + 1j * g * TH + s * disc) / (2 * F0 * T) for s in (1, -1)], key=abs)
    got = sorted([pr.lam1 ** 2, pr.lam2 ** 2], key=abs)
    np.testing.assert_allclose(np.array(got, dtype=complex), np.array(roots), rtol=1e-9)


@pytest.mark.parametrize("Wo,g", CASES)
def test_script_streaming_displacement_law(Wo, g):
    """<U_Y>/beta = <P1> - theta <P1>'' (TimeAvgUyTheory in the script) against finite differences of <P1>
    evaluated independently at Z and Z +/- h."""
    d = paper_case(Wo, g)
    Z = np.linspace(0, 1, 1001)
    P1 = theory.streaming(Wo, g, d.theta, d.vartheta, Z=Z, variant=PUB).P1
    UY, _ = theory.streaming_displacements(Wo, d.theta, d.vartheta, Z, P1, d.uz_shear, d.uz_grad, variant=PUB)
    Zc = Z[100:-100:100]
    P = lambda z: theory.streaming(Wo, g, d.theta, d.vartheta, Z=np.sort(z), variant=PUB).P1
    expected = P(Zc) - d.theta * fd2(P, Zc, h=1e-3)
    np.testing.assert_allclose(UY[100:-100:100], expected, atol=1e-6)   # measured ~1e-7
    assert np.max(np.abs(UY[100:-100:100] - P1[100:-100:100])) > 1e-3     # the theta term matters


# --------------------------------------------------------------------------- published quadrature
def _density(pr, Z):
    """g(Z) = slip + advective-inertia density of eq:Q1_avg (exact Y moment)."""
    from theory.streaming import _inertia_density_moment, _slip_density
    return _slip_density(pr, Z) + _inertia_density_moment(pr, Z, womersley.inertia_moment(pr.Wo))


@pytest.mark.parametrize("variant", theory.VARIANTS)
@pytest.mark.parametrize("Wo,g", [(2.0, 1.0), (3.0, 1.5)])
def test_published_quadrature_converges_at_rate_2(variant, Wo, g):
    th, vth = params.paper_foundation(g)
    ex = theory.streaming(Wo, g, th, vth, Z=np.linspace(0, 1, 50), variant=variant)
    eQ, eP = [], []
    for m in (1, 2, 4, 8):                             # nested grids: 50, 99, 197, 393 stations
        r = theory.streaming(Wo, g, th, vth, nz=1 + 49 * m, quadrature="published", variant=variant)
        eQ.append(r.Q1 - ex.Q1)
        eP.append(np.max(np.abs(r.P1[::m] - ex.P1)))
    rate_Q = np.log2(np.abs(eQ[:-1]) / np.abs(eQ[1:]))
    rate_P = np.log2(np.array(eP[:-1]) / np.array(eP[1:]))
    np.testing.assert_allclose(rate_Q, 2.0, atol=0.01)
    np.testing.assert_allclose(rate_P, 2.0, atol=0.01)
    # at the script's 50 stations: below 0.1% of <Q1> and of max|<P1>| ...
    assert abs(eQ[0]) < 1e-3 * abs(ex.Q1) and eP[0] < 1e-3 * np.max(np.abs(ex.P1))
    # ... and equal to the Euler-Maclaurin leading term h^2/12 [g'(1) - g'(0)] (next term O(h^4))
    e = 1e-5                                           # one-sided second-order differences of g
    g0, g1 = (_density(ex.primary, np.array([z, z + e * s, z + 2 * e * s])) for z, s in ((0.0, 1), (1.0, -1)))
    dg0 = (-3 * g0[0] + 4 * g0[1] - g0[2]) / (2 * e)
    dg1 = (3 * g1[0] - 4 * g1[1] + g1[2]) / (2 * e)
    h = 1 / 49
    assert eQ[0] == pytest.approx(h ** 2 / 12 * (dg1 - dg0), rel=1e-3)   # measured 1.3e-4


def test_published_script_theory_bvp_equals_exact_moment():
    """The published script's theory (bvp in Y at the 50 stations) against the exact Y moment on the
    same stations: the inner BVP (tol 1e-6) adds far less than the trapezoidal error (~1e-4)."""
    Wo, g = 2.0, 1.0
    th, vth = params.paper_foundation(g)
    kw = dict(variant=PUB, quadrature="published")
    bv = theory.streaming(Wo, g, th, vth, method="bvp", **kw)
    ex = theory.streaming(Wo, g, th, vth, method="exact", **kw)
    assert bv.Z.size == 50
    assert abs(bv.Q1 - ex.Q1) < 1e-6
    assert np.max(np.abs(bv.P1 - ex.P1)) < 1e-6
    assert bv.Q1_slip == ex.Q1_slip                              # identical slip densities and trapz
    c = theory.for_case(paper_case(Wo, g), method="bvp", **kw)
    assert c["Q1"] == pytest.approx(bv.Q1, rel=1e-12)


def test_published_quadrature_flow_control():
    """Flow control: <P1> = -12 int_Z^1 g dZ by the trapezoid on the stations (the script's flipped trapz)."""
    Wo, g = 2.0, 1.0
    r = theory.streaming(Wo, g, TH, VTH, control="flow", quadrature="published", variant=PUB)
    dens = _density(r.primary, r.Z)
    panels = 0.5 * (dens[1:] + dens[:-1]) * np.diff(r.Z)
    expected = -12 * np.concatenate([np.cumsum(panels[::-1])[::-1], [0.0]])
    np.testing.assert_allclose(r.P1, expected, rtol=1e-12, atol=1e-15)
    assert r.Q1 == 0.0 and r.P1[-1] == 0.0
