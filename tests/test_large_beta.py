"""The time domain at large beta (issue 26 item 2): a start from rest without a load jump, and a
round-off floor measured where Newton reaches round-off instead of a fixed limit.  Tiny meshes."""
import math

import numpy as np
import pytest

pytest.importorskip("dolfin")

import alefsi  # noqa: E402
from alefsi.case import Case, preset  # noqa: E402
from alefsi.timedomain.solver import PROBE_SMALL_LOAD, FSISolver  # noqa: E402

pytestmark = pytest.mark.dolfin


@pytest.mark.parametrize("beta, probe_load", [(0.0034, 1.0), (0.3, PROBE_SMALL_LOAD)])
def test_the_roundoff_floor_is_a_roundoff_level(beta, probe_load):
    """At the paper's beta 3 Newton iterations at the full load reach round-off (that level is the
    floor, as before); at beta = 0.3 they do not (the full-load residual after 3 iterations is far
    above round-off: with it as the floor every step would stop unconverged), and the floor is the
    linear regime's level scaled by the load: round-off, ~1e-11 of the load."""
    s = FSISolver(Case.from_dimensionless(2.0, 1.0, beta=beta), preset("tiny"))
    assert s.probe_load == probe_load
    assert s.r_floor < 1e-10 * s.r_scale
    if probe_load != 1.0:
        assert s._probe(1.0) > 100 * s.r_floor        # what the fixed limit accepted before


def test_a_start_from_rest_at_large_beta_ramps_the_inlet_amplitude(tmp_path):
    """beta > 0.05 from rest: p_in = r(t) p0 cos t over the first cycle, r = (1 - cos(t/2))/2, then
    p0 cos t (series.npz: P_in = p_in/p0 of every step); at the paper's beta, and with
    ramp_cycles = 0, no ramp."""
    num = preset("tiny", cycles=2, steps_per_cycle=24)
    t = num.dt * np.arange(1, 49)
    r = np.where(t < 2 * math.pi, 0.5 * (1 - np.cos(t / 2)), 1.0)
    big = Case.from_dimensionless(2.0, 1.0, beta=0.1)
    for k, (case, n, want) in enumerate(((big, num, r * np.cos(t)),
                                         (Case.paper(2.0, 1.0), num, np.cos(t)),
                                         (big, num.with_(ramp_cycles=0.0), np.cos(t)))):
        alefsi.simulate(case, n, quiet=True, compare=False, out=tmp_path / str(k))
        with np.load(tmp_path / str(k) / "series.npz") as z:
            assert np.allclose(z["P_in"], want, atol=1e-13), k


def test_the_defaults_at_large_beta_move_the_mesh_algebraically_and_relax_the_coupling():
    """auto: the algebraic mesh and Aitken relaxation above beta = 0.05 (structured, serial), the
    paper's elastic mesh and plain coupling at the paper's beta and on mshr meshes; an explicit
    choice is kept."""
    num = preset("fast")
    assert num.mesh_motion_for(0.3) == "algebraic" and num.coupling_relax_for(0.3) == "aitken"
    assert num.mesh_motion_for(0.0034) == "elastic" and num.coupling_relax_for(0.0034) == "none"
    assert num.mesh_motion_for(0.3, serial=False) == "elastic"
    assert num.with_(mesh="mshr").mesh_motion_for(0.3) == "elastic"
    assert num.with_(mesh_motion="elastic").mesh_motion_for(0.3) == "elastic"
    assert num.with_(coupling_relax="none").coupling_relax_for(0.3) == "none"
    assert num.with_(mesh_motion="algebraic").mesh_motion_for(0.001) == "algebraic"


def test_the_algebraic_map_carries_the_interface_down_vertical_lines():
    """uhat(z, y) = (y/h0) u_I(z) in the fluid and u_s on the solid, exactly (the structured mesh's
    fluid vertices sit below interface vertices); with the gap closed by 90 % at mid-channel and an
    axial shift of 0.3 h0 no fluid cell folds: the smallest det F is the continuum map's, 1 + u_y/h0
    = 0.1 at mid-channel (where u_I' = 0), to O(dz/l) ~ 3 %."""
    case = Case.from_dimensionless(2.0, 1.0, beta=0.3)
    s = FSISolver(case, preset("tiny", mesh_motion="algebraic"))
    l, h0 = case.length, case.h0
    X = s.Vm.tabulate_dof_coordinates().reshape(-1, 2)
    dz, dy = (np.asarray(s.Vm.sub(k).dofmap().dofs()) for k in (0, 1))
    shape = lambda z: np.sin(math.pi * z / l) ** 2
    u = np.zeros(len(X))
    u[dz], u[dy] = 0.3 * h0 * shape(X[dz, 0]), -0.9 * h0 * shape(X[dy, 0])
    s.us_target.vector().set_local(u)
    s.mesh_map.apply(s.us_target, s.uhat, s.bcs.mesh_fixed)
    got = s.uhat.vector().get_local()
    scale = np.clip(X[:, 1] / h0, 0.0, 1.0)            # 1 on the solid, y/h0 in the fluid
    assert np.abs(got - scale * u).max() < 1e-12 * h0
    J, _, _ = s.min_det_F()
    assert 0.09 < J < 0.11


def test_aitken_relaxation_converges_to_the_same_state():
    """Where the plain coupling converges (beta 0.03), the relaxed one reaches the same fixed point:
    the series agree to 10 coupling_rtol of their size (the coupling test's own accuracy)."""
    case = Case.from_dimensionless(2.0, 1.0, beta=0.03)
    plain, relaxed = (alefsi.simulate(case, preset("tiny", cycles=1, coupling_relax=relax), quiet=True,
                                      compare=False) for relax in ("none", "aitken"))
    tol = 10 * preset("tiny").coupling_rtol
    for name in ("P", "UY", "UZ"):
        a, b = getattr(plain, name), getattr(relaxed, name)
        assert np.abs(a - b).max() <= tol * np.abs(a).max(), name


def test_a_start_from_rest_at_beta_03_runs_with_the_defaults_and_agrees_with_the_elastic_mesh(tmp_path):
    """beta = 0.3 from rest on the tiny mesh: the defaults (algebraic mesh, Aitken coupling) run to
    the end without a mesh Newton iteration; the paper's elastic mesh with plain coupling gives the
    same periodic answer up to the discretisation (only interior fluid vertices sit elsewhere; measured
    0.7 % of max |<P>/beta| and 0.15 % of max |P0| on this mesh): within 2 % and 0.5 %."""
    case = Case.from_dimensionless(2.0, 1.0, beta=0.3)
    new = alefsi.simulate(case, preset("tiny", init="rest"), quiet=True, compare=False,
                          out=tmp_path / "new")
    with np.load(tmp_path / "new" / "series.npz") as z:
        assert z["newton_mesh"].sum() == 0 and len(z["P"]) == preset("tiny").n_steps
        assert all(np.isfinite(z[k]).all() for k in ("P", "UY", "UZ"))
    # the wall moves the interface next to a clamped end toward its plane (the smallest opening)
    assert 0.0 < new.summary["corner_opening"] < 1.0 and new.summary["corner_end"] in ("inlet", "outlet")
    old = alefsi.simulate(case, preset("tiny", init="rest", mesh_motion="elastic",
                                       coupling_relax="none"), quiet=True, compare=False)
    for name, tol in (("P1_sim", 0.02), ("P0_sim", 0.005)):
        a, b = np.asarray(getattr(new, name)), np.asarray(getattr(old, name))
        assert np.abs(a - b).max() <= tol * np.abs(b).max(), name


def test_the_algebraic_mesh_is_refused_under_mpi_and_a_wrong_choice_is_a_one_line_error():
    """The map gathers no interface across ranks: an explicit "algebraic" on 2 ranks is refused
    before the run (auto falls back to the elastic mesh there); an unknown choice names the field."""
    from alefsi.config.validate import check_run
    from alefsi.errors import InputError
    case = Case.from_dimensionless(2.0, 1.0, beta=0.3)
    with pytest.raises(InputError, match="mesh_motion"):
        check_run(case, preset("fast", lu_method="mumps", mesh_motion="algebraic"), "time", ranks=2)
    check_run(case, preset("fast", lu_method="mumps"), "time", ranks=2)
    with pytest.raises(InputError, match="coupling_relax"):
        preset("fast", coupling_relax="secant")


def test_a_theory_start_above_beta_005_starts_from_rest_with_the_ramp(tmp_path):
    """init "theory" (the fast preset's) at beta = 0.1 starts from rest, with the ramp and a warning
    in run.log; at beta = 0.03 the theory's state as before (no ramp: p_in = p0 cos t)."""
    num = preset("tiny", cycles=1, init="theory")
    t = num.dt * np.arange(1, num.n_steps + 1)
    ramp = 0.5 * (1 - np.cos(t / 2))
    for k, (beta, want) in enumerate(((0.1, ramp * np.cos(t)), (0.03, np.cos(t)))):
        alefsi.simulate(Case.from_dimensionless(2.0, 1.0, beta=beta), num, quiet=True, compare=False,
                        out=tmp_path / str(k))
        with np.load(tmp_path / str(k) / "series.npz") as z:
            assert np.allclose(z["P_in"], want, atol=1e-13), beta
        log = (tmp_path / str(k) / "run.log").read_text()
        assert ("starting from rest" in log) == (beta > 0.05)
    assert num.start_for(0.1) == "rest" and num.start_for(0.03) == "theory"
