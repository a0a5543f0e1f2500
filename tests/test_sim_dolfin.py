"""Verification of the ALE-FSI solver on tiny meshes (needs legacy FEniCS).

Layered as the style guide asks: exact limits (rigid-wall Womersley flow, quasi-static inflation,
small-strain material law) -> theory vs simulation (streaming) -> solver failure handling.
Expected values come from closed forms written out here, never from alefsi itself.
"""

import numpy as np
import pytest

dolfin = pytest.importorskip("dolfin")

import alefsi  # noqa: E402
from alefsi.case import Case, Numerics, preset  # noqa: E402

pytestmark = pytest.mark.dolfin


def f0_womersley(Wo):
    """Flow rate per unit -dP/dZ of oscillatory plane Poiseuille flow (channel units)."""
    x = 1j ** 1.5 * Wo / 2
    return 1.0 / (1j * Wo ** 2) * (1.0 - np.tan(x) / x)


# --------------------------------------------------------------------------- material law
def _eval_tensor(expr):
    mesh = dolfin.UnitSquareMesh(1, 1)
    dx = dolfin.dx(domain=mesh)
    return np.array([[dolfin.assemble(expr[i, j] * dx) for j in range(2)] for i in range(2)])


@pytest.mark.parametrize("law", ["neohookean", "svk"])
def test_material_law_reduces_to_linear_elasticity(law):
    from alefsi.fem.forms import neo_hookean_S, svk_S
    mu, nu = 1.3, 0.45
    lam = 2 * mu * nu / (1 - 2 * nu)
    K = lam + 2 * mu / 3
    rng = np.random.default_rng(1)
    A0 = rng.standard_normal((2, 2))
    errs = []
    for scale in (1e-3, 1e-4):
        A = scale * A0
        F = dolfin.as_matrix((A + np.eye(2)).tolist())
        S = neo_hookean_S(F, mu, K) if law == "neohookean" else svk_S(F, mu, lam)
        S_num = _eval_tensor(S)
        eps = 0.5 * (A + A.T)
        S_lin = lam * np.trace(eps) * np.eye(2) + 2 * mu * eps
        errs.append(np.linalg.norm(S_num - S_lin) / np.linalg.norm(S_lin))
    # relative difference is O(strain): below 20 |A| and shrinking ~10x with the strain
    assert errs[0] < 20 * 1e-3 * np.abs(A0).max()
    assert errs[1] < errs[0] / 5
    # stress-free reference state (fails without the +1 of the plane-strain I1)
    S0 = _eval_tensor(neo_hookean_S(dolfin.Identity(2), mu, K))
    assert np.abs(S0).max() < 1e-12


# --------------------------------------------------------------------------- sampling operator
def test_sampling_operators_exact_for_linear_fields():
    from alefsi.fem.channel import ChannelProblem
    case = Case.from_dimensionless(1.0, 1.0, eps_f=0.1)
    num = Numerics(mesh="structured", nz=20, ny_fluid=3, ny_solid=2, n_stations=11)
    ch = ChannelProblem(case, num)
    W, Vm, layout = ch.quasi_direct()
    s = ch.sampler(layout, 11)
    vp = dolfin.interpolate(dolfin.Expression(("x[1]*(1-x[1])", "0", "2 + 0.1*x[0] + 3*x[1]"),
                                              degree=2), W)
    uh = dolfin.interpolate(dolfin.Expression(("x[0]", "0.5*x[0]+x[1]"), degree=1), Vm)
    z = s.Z * case.length
    assert np.allclose(s.pressure(vp.vector().get_local()), 2 + 0.1 * z + 1.5, atol=1e-10)
    uy, uz = s.interface(uh.vector().get_local())
    assert np.allclose(uz, z, atol=1e-7) and np.allclose(uy, 0.5 * z + 1.0, atol=1e-7)  # stations clipped 1e-9 l inside
    q = s.flow_rates(vp.vector().get_local())
    # P1 interpolant of y(1-y) on 3 rows: exact integral of the piecewise-linear interpolant
    yk = np.linspace(0, 1, 4)
    q_exact = np.trapz(yk * (1 - yk), yk)
    assert np.allclose(q, q_exact, atol=1e-10)


def test_mesh_ids_and_conformity():
    from alefsi.fem.mesh import Ids, build_mesh
    case = Case.from_dimensionless(1.0, 1.0, eps_f=0.1)
    cm = build_mesh(case, Numerics(mesh="structured", nz=10, ny_fluid=3, ny_solid=2))
    ds = dolfin.Measure("ds", domain=cm.mesh, subdomain_data=cm.facets)
    dS = dolfin.Measure("dS", domain=cm.mesh, subdomain_data=cm.facets)
    dx = dolfin.Measure("dx", domain=cm.mesh, subdomain_data=cm.cells)
    one = dolfin.Constant(1.0)
    L = case.length
    assert dolfin.assemble(one * ds(Ids.INLET)) == pytest.approx(1.0)
    assert dolfin.assemble(one * ds(Ids.SOLID_TOP)) == pytest.approx(L)
    assert dolfin.assemble(one * dS(Ids.INTERFACE)) == pytest.approx(L)
    assert dolfin.assemble(one * dx(Ids.FLUID)) == pytest.approx(L * 1.0)
    assert dolfin.assemble(one * dx(Ids.SOLID)) == pytest.approx(L * case.b0)


def test_mshr_mesh_conforms():
    from alefsi.fem.mesh import Ids, build_mesh
    case = Case.from_dimensionless(1.0, 1.0, eps_f=0.2)
    cm = build_mesh(case, Numerics(mesh="mshr", resolution=20))
    dS = dolfin.Measure("dS", domain=cm.mesh, subdomain_data=cm.facets)
    assert dolfin.assemble(dolfin.Constant(1.0) * dS(Ids.INTERFACE)) == pytest.approx(case.length)


# --------------------------------------------------------------------------- exact limits
def test_rigid_wall_limit_is_womersley_flow_first_order_in_time():
    """gamma -> 0 (G ~ 1e5 mu omega): flow-rate harmonic = f0(Wo) (-dP/dZ), -dP/dZ = 1.

    Backward Euler is first order: the complex relative error |Q0a/f0 - 1| measured 0.024 (40
    steps/cycle) and 0.011 (80), spatial floor ~0.001 at ny_fluid = 8."""
    from alefsi.output.results import first_harmonic
    Wo = 2.0
    case = Case.from_dimensionless(Wo, 1e-4, beta=1e-6, eps_f=0.1)      # p0 = 1 mu omega
    f0 = f0_womersley(Wo)
    err = {}
    for spc in (40, 80):
        num = Numerics(mesh="structured", nz=40, ny_fluid=8, ny_solid=2, steps_per_cycle=spc,
                       cycles=2, n_stations=21)
        res = alefsi.simulate(case, num, compare=False, quiet=True)
        Qa = [first_harmonic(Q, res.times, spc) for Q in (res.Q_in, res.Q_out)]
        err[spc] = max(abs(q / f0 - 1) for q in Qa)
    Qa_in = Qa[0]
    assert abs(Qa_in) / abs(f0) == pytest.approx(1.0, abs=0.02)
    assert abs(np.angle(Qa_in / f0)) < 0.03
    assert 1.6 < err[40] / err[80] < 2.8                  # first-order convergence in dt
    # and the pressure is linear, in phase with the inlet
    assert np.abs(res.P0_sim[2:-2] - (1 - res.Z[2:-2])).max() < 0.01


def test_quasi_static_inflation():
    """Wo, gamma -> 0: P = (1-Z) cos T, U_Y = P, U_Z = uz_shear/2 + uz_grad (Poiseuille shear)."""
    case = Case.from_dimensionless(0.3, 0.002, beta=1e-3, eps_f=0.05)
    num = Numerics(mesh="structured", nz=80, ny_fluid=4, ny_solid=4, steps_per_cycle=32, cycles=1,
                   n_stations=21)
    res = alefsi.simulate(case, num, compare=False, quiet=True)
    Z = res.Z
    inner = (Z >= 0.25) & (Z <= 0.75)
    P_T0 = res.P[-1]                       # t = 2 pi: cos T = 1
    assert np.abs(P_T0[inner] - (1 - Z[inner])).max() < 0.01
    # measured max deviation 0.006 (clamping layers decay over ~0.2 l at eps = 0.05)
    assert np.abs(res.UY_T0[inner] - (1 - Z[inner])).max() < 0.03
    g = case.groups
    # tau_w = dV/dY at the wall = -(-dP/dZ)/2 for Poiseuille flow, U_Z = -(uz_shear tau_w + uz_grad dP/dZ)
    uz_theory = 0.5 * g.uz_shear + g.uz_grad
    # U_Z relaxes more slowly to the clamps (measured 4 % at Z = 0.25, 1.2 % at Z = 0.3)
    mid = (Z >= 0.3) & (Z <= 0.7)
    assert np.abs(res.UZ_T0[mid] / uz_theory - 1).max() < 0.02


# --------------------------------------------------------------------------- failure handling
def test_coupling_failure_raises_solver_error(tmp_path):
    from alefsi.timedomain.solver import SolverError
    case = Case.paper(2.0, 1.0)
    num = preset("tiny", coupling_max_iter=1, coupling_rtol=1e-14, coupling_atol=1e-14)
    with pytest.raises(SolverError) as exc:
        alefsi.simulate(case, num, out=tmp_path / "run", compare=False, quiet=True)
    assert exc.value.step == 1 and len(exc.value.history) == 2
    assert "FAILED" in (tmp_path / "run" / "run.log").read_text()
    assert int(np.load(tmp_path / "run" / "series.npz")["failed_step"]) == 1


# --------------------------------------------------------------------------- CLI and outputs
def test_cli_simulate_writes_run_directory(tmp_path, capsys):
    import json

    from alefsi.cli import main
    out = tmp_path / "run"
    rc = main(["simulate", "--Wo", "2", "--gamma", "1", "--preset", "tiny", "--cycles", "1",
               "--xdmf-phases", "0,3.1416", "--out", str(out), "--quiet", "--no-compare", "--json"])
    assert rc == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["steps"] == 24 and s["numerics"]["cycles"] == 1
    assert s["case"]["dimensionless"]["Wo"] == pytest.approx(2.0, rel=1e-5)
    for key in ("Z", "P1_sim", "P0_sim_re", "P0_sim_im", "UY1_sim", "UZ1_sim"):
        assert len(s[key]) == 33
    ser = np.load(out / "series.npz")
    assert ser["P"].shape == (24, 33) and ser["Q_in"].shape == (24,)
    assert (out / "fields.xdmf").exists() and (out / "run.log").read_text().strip()
    snap = np.load(out / "snapshot_T0.npz")
    nv = snap["coordinates"].shape[0]
    assert snap["triangles"].shape == (448, 3) and set(np.unique(snap["cell_domain"])) == {1, 2}
    assert all(snap[k].shape == (nv,) for k in ("p", "vz", "uy", "uz"))
    solid_top = np.isclose(snap["coordinates"][:, 1], 2.0)
    assert np.all(snap["p"][solid_top] == 0) and np.all(snap["uy"][solid_top] == 0)
    # the interface moves with the sampled series: u_y/(beta h0) at the last step
    s_beta = s["case"]["dimensionless"]["beta"]
    iface = np.isclose(snap["coordinates"][:, 1], 1.0)
    zc = snap["coordinates"][iface, 0] / s["case"]["scaled"]["l"]
    order = np.argsort(zc)
    uy_snap = np.interp(np.asarray(s["Z"]), zc[order], snap["uy"][iface][order]) / s_beta
    assert np.allclose(uy_snap, ser["UY"][-1], atol=1e-6)
    assert not list(out.glob(".*.tmp"))               # atomic writes leave no temp files
    printed = json.loads(capsys.readouterr().out)
    assert printed["steps"] == 24


def test_stop_criterion_ends_the_run_at_the_first_cycle_below_it():
    """The cycle changes of a run without the criterion, c2 > c3 (the transient decays); with
    stop_tol between them the run goes on after cycle 2 and stops after cycle 3, with the same
    changes (the criterion does not touch the arithmetic)."""
    case = Case.paper(2.0, 1.0)
    ref = alefsi.simulate(case, preset("tiny", cycles=3), compare=False, quiet=True)
    c2, c3 = ref.summary["cycle_change_P"]
    assert c3 < c2
    res = alefsi.simulate(case, preset("tiny", cycles=5, stop_tol=(c2 * c3) ** 0.5), compare=False,
                          quiet=True)
    s = res.summary
    assert s["stopped_early"] and s["cycles_completed"] == 3 and s["steps"] == 72
    assert s["cycle_change_P"] == pytest.approx([c2, c3], rel=1e-12)


def test_graded_structured_mesh():
    """grade_z / grade_y: same topology, ends refined by (1 - a)/(1 + a) against the middle, exact
    domain, interface rows kept at y = h0, all boundary ids present."""
    from alefsi.fem.mesh import build_mesh, grade
    case = Case.from_dimensionless(1.0, 1.0, eps_f=0.1)
    a = 0.5
    num = Numerics(mesh="structured", nz=40, ny_fluid=6, ny_solid=2, grade_z=a, grade_y=a)
    cm = build_mesh(case, num)
    uni = build_mesh(case, Numerics(mesh="structured", nz=40, ny_fluid=6, ny_solid=2))
    assert cm.mesh.num_cells() == uni.mesh.num_cells()
    z = np.unique(np.round(cm.mesh.coordinates()[:, 0], 12))
    assert len(z) == 41 and z[0] == 0.0 and z[-1] == pytest.approx(case.length, rel=1e-14)
    dz = np.diff(z)
    assert np.all(dz > 0)
    assert dz[0] / dz[20] == pytest.approx((1 - a) / (1 + a), rel=0.02)       # cell sizes ~ dx/dxi
    y = np.unique(np.round(cm.mesh.coordinates()[:, 1], 12))
    yf = y[y <= case.h0 + 1e-12]
    assert len(yf) == 7 and yf[-1] == pytest.approx(case.h0) and np.diff(yf)[0] < np.diff(yf)[3]
    assert np.allclose(grade(np.array([0.0, 0.5, 1.0]), a), [0.0, 0.5, 1.0])
    with pytest.raises(ValueError, match="grade_z"):
        Numerics(grade_z=1.0)
