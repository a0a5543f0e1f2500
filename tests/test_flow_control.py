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
