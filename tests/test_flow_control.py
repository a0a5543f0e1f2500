"""Flow-rate control (paper Appendix B) in every method: the inlet pressure is the unknown that makes
the inflow q0 cos T (the time domain: one scalar per step, a bordered Newton; the perturbation
method: one per order).  Tiny meshes."""
import numpy as np
import pytest

pytest.importorskip("dolfin")

import alefsi  # noqa: E402
from alefsi.case import Case, preset  # noqa: E402
from alefsi.errors import InputError  # noqa: E402

pytestmark = pytest.mark.dolfin


def _p_in(res) -> complex:
    return complex(*res.summary["inlet_pressure"]["amplitude_over_p_c"])


def test_time_domain_flow_control_imposes_the_inflow_and_converges_to_the_perturbation_fem():
    """beta = 1e-4 (the O(beta^2) content is negligible): the inflow's first harmonic is q0 (its
    scale: 1) at every time step; the inlet pressure and the first harmonic of P converge to the
    perturbation FEM's at second order in dt (BDF2, tau_M's step held fixed), <P>/beta too."""
    case = Case.from_dimensionless(2.0, 1.0, beta=1e-4, control="flow")
    pt = alefsi.simulate(case, preset("tiny", stab_steps_per_cycle=24), method="perturbation",
                         quiet=True, compare=False)
    m = np.abs(pt.P1_sim).max()
    err = []
    for spc in (24, 48, 96):
        num = preset("tiny", newton="reuse-lu", lu_method="superlu", scheme="bdf2", cycles=3,
                     steps_per_cycle=spc, stab_steps_per_cycle=24, init="perturbation")
        td = alefsi.simulate(case, num, quiet=True, compare=False)
        assert td.summary["control"] == "flow"
        assert np.allclose(td.summary["Q_in_harmonic"], pt.summary["Q_in_harmonic"], atol=1e-8)
        assert abs(complex(*td.summary["Q_in_harmonic"]) - 1.0) < 1e-7
        err.append((abs(_p_in(td) - _p_in(pt)), np.abs(td.P0_sim - pt.P0_sim).max(),
                    np.abs(td.P1_sim - pt.P1_sim).max() / m))
    err = np.array(err)
    order = np.log2(err[:-1] / err[1:])
    assert np.all((order[:, :2] > 1.8) & (order[:, :2] < 2.3)), order
    assert np.all(order[:, 2] > 1.8) and err[-1, 2] < 0.01, (order, err)


def test_flow_control_refusals_name_what_to_change(tmp_path):
    flow = Case.from_dimensionless(2.0, 1.0, control="flow")
    with pytest.raises(InputError, match="reuse-lu"):
        alefsi.simulate(flow, preset("tiny"), out=tmp_path / "a")          # dolfin's Newton
    with pytest.raises(InputError, match="neumann"):
        alefsi.simulate(flow, preset("tiny", newton="reuse-lu", inlet="dirichlet-p"), out=tmp_path / "b")
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_harmonic_balance_with_flow_control_is_the_perturbation_fem_at_small_beta():
    """The inlet pressure as one more unknown of the harmonic-balance state (fem.monolithic.
    FlowControlled: one scalar per phase, the inflow its equation): at beta = 1e-4 the inflow at
    every phase is q0 cos T_j, and <P>/beta, P0 and the inlet pressure's harmonics equal the
    perturbation FEM's (measured 1e-6 of max|<P1>|, 1.5e-5, 4e-6)."""
    from alefsi.fem.monolithic import FlowControlled, MonolithicProblem
    from alefsi.harmonic.balance import HarmonicBalance, fourier_coefficients, reduce_periodic
    case = Case.from_dimensionless(2.0, 1.0, beta=1e-4, control="flow")
    num = preset("tiny")
    pt = alefsi.simulate(case, num, method="perturbation", quiet=True, compare=False)
    fc = FlowControlled(MonolithicProblem(case, num))
    st = HarmonicBalance(fc, 1).solve()
    res = reduce_periodic(st, fc, num.steps_per_cycle)[0]
    q = np.array([fc.sample(w)["Q_in"] for w in st.W])
    assert np.allclose(q, np.cos(st.T), atol=1e-7)
    assert np.abs(res.P1_sim - pt.P1_sim).max() < 1e-4 * np.abs(pt.P1_sim).max()
    assert np.abs(res.P0_sim - pt.P0_sim).max() < 1e-4
    c = fourier_coefficients(np.array([fc.inlet_pressure(w) for w in st.W])) / case.p0
    assert abs(2 * c[1] - _p_in(pt)) < 1e-4 * abs(_p_in(pt))
    assert c[0].real / case.beta == pytest.approx(pt.summary["inlet_pressure"]["mean_over_beta_p_c"],
                                                  rel=1e-4)


def test_harmonic_balance_run_with_flow_control_reports_the_inlet_pressure(tmp_path):
    """Through the method's entry (alefsi.simulate, the registry, check_run): flow control is
    honoured, not refused; the summary says so and carries the inlet pressure the inflow needs,
    the perturbation FEM's to O(beta) (beta = 1e-3, tiny mesh: measured 2.6e-5 relative, the mean
    4e-5, the inflow's harmonic 4e-9 from q0)."""
    case = Case.from_dimensionless(2.0, 1.0, beta=1e-3, control="flow")
    num = preset("tiny")
    pt = alefsi.simulate(case, num, method="perturbation", quiet=True, compare=False)
    hb = alefsi.simulate(case, num, method="harmonic-balance", quiet=True, compare=False,
                         out=tmp_path / "hb")
    s = alefsi.load(tmp_path / "hb").summary
    assert s["control"] == "flow" and hb.summary["control"] == "flow"
    assert abs(complex(*s["Q_in_harmonic"]) - 1.0) < 1e-6
    assert abs(_p_in(hb) - _p_in(pt)) < 1e-3 * abs(_p_in(pt))
    assert abs(_p_in(hb) - 1.0) > 0.5                     # not the pressure-control amplitude
    assert s["inlet_pressure"]["mean_over_beta_p_c"] == pytest.approx(
        pt.summary["inlet_pressure"]["mean_over_beta_p_c"], rel=1e-3)
