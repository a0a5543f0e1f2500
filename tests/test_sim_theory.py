"""Theory vs simulation on a coarse paper case (gamma = 1, Wo = 2): primary pressure and streaming.

Tolerances (justified by measurement, preset "quick": 2048 cells, 50 steps/cycle, 3 cycles):
measured rmse_P = 0.026, rmse_P1 = 0.011.  Backward Euler at 50 steps/cycle lags the primary flow by
~omega dt/2 = 0.06 rad; the streaming pressure is quadratic in the primary fields, so errors up to
~10 % of max <P1> (~0.475) are expected at this resolution: we require rmse_P < 0.05 and
rmse_P1 < 0.04 (a missing streaming term gives rmse_P1 ~ 0.3, a sign error ~ 0.6).
The rectified flux <Q>/beta at the inlet and at the outlet vs the theory's <Q1> (0.0930 here):
measured 0.0868 / 0.0855 with this preset (0.0945 / 0.0945 with the periodic fast preset on a 2.6k-cell
mesh); the slip part of <Q1> alone is 0.0782.  We require 10 %, and in/out equal to 3 % (the mean
volume of the channel still changes after 3 cycles from rest: <q_in> - <q_out> = dV/dt averaged).
"""
import pytest

dolfin = pytest.importorskip("dolfin")
theory = pytest.importorskip("theory.streaming")

import alefsi  # noqa: E402
from alefsi.case import Case, preset  # noqa: E402

pytestmark = [pytest.mark.dolfin, pytest.mark.slow]


def test_streaming_pressure_matches_theory(tmp_path):
    case = Case.paper(2.0, 1.0)
    res = alefsi.simulate(case, preset("quick"), out=tmp_path / "run", quiet=True)
    rm = res.summary["rmse"]
    assert rm["rmse_P"] < 0.05
    assert rm["rmse_P1"] < 0.04
    # the streaming pressure is positive inside the channel and vanishes at both ends
    P1 = res.P1_sim
    assert P1[len(P1) // 2] > 0.3
    assert abs(P1[0]) < 0.05 and abs(P1[-1]) < 0.05
    # outputs exist and summary.json carries the arrays and the RMSEs
    import json
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert len(s["Z"]) == 201 and "rmse_P1" in s["rmse"] and s["mesh"]["cells"] == 2048
    assert (tmp_path / "run" / "series.npz").exists()
    Q1 = rm["theory"]["Q1"]
    assert abs(s["Q1_in_sim"] - Q1) < 0.1 * Q1
    assert abs(s["Q1_in_sim"] - s["Q1_out_sim"]) < 0.03 * abs(Q1)
