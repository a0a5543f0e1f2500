"""The fast simulation path (issue 4): BDF2 order, kept-LU Newton = faithful Newton, spatial
convergence of the streaming pressure, and the fast preset's cycle stop.  Tiny meshes (needs dolfin).
"""
import math

import numpy as np
import pytest

dolfin = pytest.importorskip("dolfin")

import alefsi  # noqa: E402
from alefsi.case import Case, Numerics, preset  # noqa: E402

pytestmark = pytest.mark.dolfin


def test_bdf2_is_second_order_in_time_on_womersley_flow():
    """Rigid-wall limit (as in test_sim_dolfin): self-convergence of the flow-rate harmonic under
    dt -> dt/2 -> dt/4 (removes the spatial error): observed order log2(|Q20-Q40|/|Q40-Q80|),
    measured 2.05."""
    from alefsi.output.results import first_harmonic
    case = Case.from_dimensionless(2.0, 1e-4, beta=1e-6, eps_f=0.1)
    Q = {}
    for spc in (20, 40, 80):
        num = Numerics(mesh="structured", nz=40, ny_fluid=8, ny_solid=2, steps_per_cycle=spc,
                       cycles=2, n_stations=21, scheme="bdf2", newton="reuse-lu",
                       lu_method="superlu")
        res = alefsi.simulate(case, num, compare=False, quiet=True)
        Q[spc] = first_harmonic(res.Q_in, res.times, spc)
    order = math.log2(abs(Q[20] - Q[40]) / abs(Q[40] - Q[80]))
    assert order >= 1.8, order


@pytest.mark.parametrize("scheme,inner", [("be", None), ("bdf2", None), ("bdf2", 1e-2)])
def test_reuse_lu_gives_the_faithful_answer(scheme, inner):
    """Same residual, same coupling test: the reduced outputs agree to the coupling tolerance.

    The coupling stops at |R| <= coupling_rtol |R_0| (~1e-6 of a state of size O(1) in P/p0), so
    P/p0 may differ by ~coupling_rtol and <P>/(beta p0) by ~coupling_rtol/beta; we allow 10x that.
    Measured (bdf2, inner_rtol 1e-2): 9e-7 in P1, 1.6e-8 in P0."""
    case = Case.paper(2.0, 1.0)
    base = preset("tiny", scheme=scheme)
    ref = alefsi.simulate(case, base, compare=False, quiet=True)
    fast = alefsi.simulate(case, base.with_(newton="reuse-lu", lu_method="superlu", inner_rtol=inner),
                           compare=False, quiet=True)
    tol = 10 * base.coupling_rtol
    assert np.abs(fast.P0_sim - ref.P0_sim).max() < tol
    assert np.abs(fast.P1_sim - ref.P1_sim).max() < tol / case.beta
    assert np.abs(fast.UY1_sim - ref.UY1_sim).max() < tol / case.beta
    f = fast.summary["factorizations"]
    assert f["fs"] >= 1 and f["mesh"] >= 1
    assert f["fs"] + f["mesh"] < 0.1 * fast.summary["iterations"]["newton_fs_total"]
    assert ref.summary["factorizations"] == {}


def test_streaming_pressure_converges_under_mesh_refinement():
    """<P>/beta on three nested structured meshes (h, h/2, h/4 in both directions): the
    differences between successive meshes shrink at least at first order (measured RMS 0.079,
    then 0.028: ratio 0.35, observed order 1.5)."""
    case = Case.paper(2.0, 1.0)
    P1 = []
    for k in (1, 2, 4):
        num = preset("tiny", nz=16 * k, ny_fluid=2 * k, ny_solid=2 * k, scheme="bdf2",
                     newton="reuse-lu", lu_method="superlu", inner_rtol=1e-2)
        P1.append(alefsi.simulate(case, num, compare=False, quiet=True).P1_sim)
    d1 = np.sqrt(np.mean((P1[0] - P1[1]) ** 2))
    d2 = np.sqrt(np.mean((P1[1] - P1[2]) ** 2))
    order = math.log2(d1 / d2)
    assert order >= 1.0, (d1, d2, order)


def test_fast_preset_stops_on_cycle_convergence(tmp_path):
    """The fast preset ends the run once <P> stops changing (here after 3 of 4 cycles) and records
    the levers and the factorisation count in summary.json."""
    import json
    case = Case.paper(2.0, 1.0)
    num = preset("fast", nz=32, ny_fluid=4, ny_solid=3, n_stations=33)
    res = alefsi.simulate(case, num, out=tmp_path / "run", compare=False, quiet=True)
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert s["stopped_early"] and s["cycles_completed"] < num.cycles
    assert s["cycle_change_P"][-1] < num.stop_tol
    assert s["scheme"] == "bdf2" and s["newton"] == "reuse-lu"
    assert s["numerics"]["lu_method"] == num.lu_method
    assert s["factorizations"]["fs"] >= 1
    assert res.summary["steps"] == s["steps"]


def test_numerics_validates_the_levers():
    with pytest.raises(ValueError, match="scheme"):
        Numerics(scheme="rk4")
    with pytest.raises(ValueError, match="newton"):
        Numerics(newton="quasi")
    with pytest.raises(ValueError, match="lu_method"):
        Numerics(lu_method="pardiso")
    with pytest.raises(ValueError, match="inner_rtol"):
        Numerics(inner_rtol=2.0)
    assert preset("paper").scheme == "be" and preset("paper-text").newton == "faithful"


def test_cli_simulate_defaults_to_the_fast_preset():
    import argparse

    from alefsi.cli.simulate import _numerics, add_simulate_parser
    ap = argparse.ArgumentParser()
    add_simulate_parser(ap.add_subparsers())
    args = ap.parse_args(["simulate", "--Wo", "2", "--gamma", "1", "--out", "x"])
    assert _numerics(args) == preset("fast")
    args = ap.parse_args(["simulate", "--Wo", "2", "--gamma", "1", "--out", "x", "--preset", "coarse",
                          "--scheme", "bdf2", "--newton", "reuse-lu", "--lu-method", "umfpack"])
    num = _numerics(args)
    assert (num.scheme, num.newton, num.lu_method, num.nz) == ("bdf2", "reuse-lu", "umfpack", 320)


def test_theory_start_gives_the_rest_start_answer():
    """init="theory" only shortens the transient: both starts converge to the same periodic state.

    Each run's remaining transient is below its last cycle-to-cycle change of <P>/p0 (the change
    decays geometrically, by 15-5000x per cycle here), so the streaming pressures <P>/(beta p0)
    must agree within (sum of the last changes)/beta plus the coupling tolerance; measured 1e-6 on
    this mesh (and 4e-4 at gamma = 1.5, Wo = 3 on the fast mesh after 4 cycles, where the rest start
    still carried 5e-5)."""
    case = Case.paper(2.0, 1.0)
    # the preset's levers with tight solver tolerances, so that the bound below is sharp
    num = preset("fast", nz=32, ny_fluid=4, ny_solid=4, n_stations=33, cycles=4, stop_tol=None,
                 coupling_rtol=1e-6, inner_rtol=1e-2)
    rest = alefsi.simulate(case, num.with_(init="rest"), compare=False, quiet=True)
    th = alefsi.simulate(case, num.with_(init="theory"), compare=False, quiet=True)
    c_rest, c_th = rest.summary["cycle_change_P"], th.summary["cycle_change_P"]
    tol = (c_rest[-1] + c_th[-1]) / case.beta + 10 * num.coupling_rtol / case.beta
    assert np.abs(th.P1_sim - rest.P1_sim).max() < tol
    assert np.abs(th.P0_sim - rest.P0_sim).max() < 1e-3
    assert c_th[0] < 0.2 * c_rest[0]          # the theory start removes most of the transient
