"""The amplitude axis (issue 19, Fig. 15): the doubling beta and the device pressure (no dolfin)."""
import math

import numpy as np
import pytest

from alefsi.data.amplitude import (amplitude_table, converged_up_to, device_pressure, doubling_beta,
                                   markdown)
from alefsi.figures import fig15, grid_cases, load_spec
from theory.params import PAPER


def test_doubling_beta_of_a_known_growth():
    """e = e0 sqrt(1 + (beta/bc)^2) doubles at beta = sqrt(3) bc; on a fine log grid the log-log
    interpolation finds it to the grid's resolution."""
    bc = 0.02
    b = np.geomspace(1e-4, 0.3, 400)
    e = 0.05 * np.sqrt(1 + (b / bc) ** 2)
    assert doubling_beta(b, e) == pytest.approx(math.sqrt(3) * bc, rel=1e-3)
    # on the figure's coarse grid it is between the two betas around the crossing
    coarse = np.array([0.001, 0.0034, 0.01, 0.03, 0.05, 0.1])
    got = doubling_beta(coarse, 0.05 * np.sqrt(1 + (coarse / bc) ** 2))
    assert 0.03 < got < 0.05


def test_doubling_beta_not_reached_or_failed():
    assert doubling_beta([0.001, 0.01, 0.1], [1.0, 1.2, 1.9]) is None
    assert doubling_beta([0.001, 0.01, 0.1], [float("nan"), 1.2, 3.0]) is None
    assert doubling_beta([0.001, 0.01, 0.1], [1.0, float("nan"), 3.0]) is None   # cannot place it
    assert doubling_beta([0.1, 0.001, 0.01], [4.0, 1.0, 1.5]) == doubling_beta([0.001, 0.01, 0.1],
                                                                               [1.0, 1.5, 4.0])


def test_device_pressure_is_the_papers_p0_at_its_beta():
    """The paper states beta ~ 0.0034 for p0 = 7584.3 Pa (its beta is rounded): within 1 %."""
    assert device_pressure(0.0034) == pytest.approx(PAPER.p0, rel=0.01)
    assert device_pressure(0.03) / device_pressure(0.0034) == pytest.approx(0.03 / 0.0034)


def test_amplitude_table_marks_failed_cases():
    rows = [{"Wo": 1.0, "gamma": 1.0, "beta": b, "rmse_P1": e}
            for b, e in ((0.001, 0.01), (0.01, 0.012), (0.1, float("nan")))]
    rows += [{"Wo": 2.0, "gamma": 1.0, "beta": b, "rmse_P1": e}
             for b, e in ((0.001, 0.02), (0.01, 0.03), (0.1, 0.08))]
    t = amplitude_table(rows)
    assert [x["Wo"] for x in t] == [1.0, 2.0]
    assert t[0]["failed"] == [0.1] and t[0]["beta_2x"] is None
    # 2 x 0.02 = 0.04 is crossed between (0.01, 0.03) and (0.1, 0.08): log-log interpolation
    s = math.log(0.04 / 0.03) / math.log(0.08 / 0.03)
    assert t[1]["beta_2x"] == pytest.approx(0.01 * 10.0 ** s, rel=1e-12)
    assert t[1]["p0_2x_Pa"] == pytest.approx(device_pressure(t[1]["beta_2x"]))
    assert t[0]["beta_ok"] == 0.01 and t[1]["beta_ok"] == 0.1
    text = markdown(t)
    assert "failed" in text and "> 0.01 (not reached where it converged)" in text and "kPa" in text


def test_converged_up_to_and_a_failure_in_between():
    assert converged_up_to([0.001, 0.01, 0.1], [1.0, 1.1, 1.2]) == 0.1
    assert converged_up_to([0.1, 0.001, 0.01], [float("nan"), 1.0, 1.1]) == 0.01
    assert converged_up_to([0.001, 0.01, 0.1], [float("nan"), 1.1, 1.2]) is None
    rows = [{"Wo": 1.0, "gamma": 1.0, "beta": b, "rmse_P1": e, "max_deflection_h0": 3 * b}
            for b, e in ((0.001, 0.01), (0.01, float("nan")), (0.1, 0.05))]
    t = amplitude_table(rows)[0]
    assert t["beta_ok"] == 0.001 and t["deflection_ok"] == pytest.approx(0.003)
    text = markdown([t])
    assert "unknown (failed case)" in text and "| 0.001 (0.003) |" in text


def test_fig15_asks_for_one_harmonic_balance_grid_per_beta():
    spec = load_spec(15)
    g = fig15.grids(spec)
    assert [x["beta"] for x in g] == spec["amplitude"]["betas"]
    assert {x["method"] for x in g} == {"harmonic-balance"}
    assert grid_cases(15) == {"harmonic-balance": 12 * len(spec["amplitude"]["betas"])}
