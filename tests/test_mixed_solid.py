"""The mixed displacement-pressure solid (issue 25 item 1; docs/solid.md), verified in layers:
the material laws (the constraint solved gives the displacement laws exactly; small strain gives
linear elasticity with the same Lame constants), the pressure projection (the cell-mean deviation),
an affine patch solved exactly (nu = 0.45 and the incompressible nu = 0.5), the channel (mixed and
displacement solids converge together at nu = 0.45; the incompressible limit is continuous and
linear in 1 - 2 nu), every method at nu = 0.5, and the choices, refusals, keys and messages.
Expected values are closed forms written here, never alefsi's own numbers.  Tiny meshes.
"""
import math

import numpy as np
import pytest

from alefsi.case import Case, Numerics, preset
from alefsi.errors import InputError
from theory.params import ParameterError, PhysicalCase

dolfin = pytest.importorskip("dolfin")

pytestmark = pytest.mark.dolfin

# the paper's device (SI), its shear modulus fixed (so only K changes with nu)
DEVICE = dict(h0=45e-6, b0=45e-6, l=1.4504e-3, rho_f=13204.0, mu_f=0.12, omega=17951.94,
              G=0.59e6 / 2.9, p0=7584.3)


MESH = None


def _dx():
    global MESH
    if MESH is None:
        MESH = dolfin.UnitSquareMesh(1, 1)
    return dolfin.dx(domain=MESH)


def _eval_tensor(expr):
    """The value of a constant 2x2 UFL expression (its inputs dolfin Constants: one compilation per
    law, whatever the numbers)."""
    return np.array([[dolfin.assemble(expr[i, j] * _dx()) for j in range(2)] for i in range(2)])


def _eval_scalar(expr):
    return dolfin.assemble(expr * _dx())


def _c(x):
    return dolfin.Constant(np.asarray(x, dtype=float))


def _lame(mu, nu):
    lam = 2 * mu * nu / (1 - 2 * nu)
    return lam, lam + 2 * mu / 3


# --------------------------------------------------------------------------- material laws
@pytest.mark.parametrize("law", ["neohookean", "svk"])
def test_mixed_law_with_its_constraint_solved_is_the_displacement_law(law):
    """p_s from g(F) + p_s/kappa = 0 turns the mixed stress into the paper's, at finite strain."""
    from alefsi.fem.forms import (neo_hookean_S, neo_hookean_S_mixed, neo_hookean_constraint,
                                  svk_S, svk_S_mixed, svk_constraint)
    mu, nu = 1.3, 0.45
    lam, K = _lame(mu, nu)
    A = np.array([[0.2, -0.1], [0.15, -0.12]])               # 10-20 % strain
    F = _c(A + np.eye(2))
    if law == "neohookean":
        p = -K * (np.linalg.det(np.eye(2) + A) - 1)
        S_mixed, S = neo_hookean_S_mixed(F, _c(mu), _c(p)), neo_hookean_S(F, _c(mu), _c(K))
        g = _eval_scalar(neo_hookean_constraint(F, _c(p), _c(1 / K)))
    else:
        C = (np.eye(2) + A).T @ (np.eye(2) + A)
        p = -lam * 0.5 * np.trace(C - np.eye(2))
        S_mixed, S = svk_S_mixed(F, _c(mu), _c(p)), svk_S(F, _c(mu), _c(lam))
        g = _eval_scalar(svk_constraint(F, _c(p), _c(1 / lam)))
    assert abs(g) < 1e-12 * abs(p)                           # p solves the constraint
    a, b = _eval_tensor(S_mixed), _eval_tensor(S)
    assert np.linalg.norm(a - b) < 1e-12 * np.linalg.norm(b)


@pytest.mark.parametrize("law", ["neohookean", "svk"])
@pytest.mark.parametrize("nu", [0.3, 0.45, 0.4999])
def test_mixed_law_reduces_to_linear_elasticity(law, nu):
    """Small strain: S -> lambda tr(eps) I + 2 mu eps with p_s = -kappa tr(eps), and the
    constraint -> tr(eps) + p_s/kappa (kappa = K, lambda): the same Lame constants."""
    from alefsi.fem.forms import (neo_hookean_S_mixed, neo_hookean_constraint, svk_S_mixed,
                                  svk_constraint)
    mu = 1.3
    lam, K = _lame(mu, nu)
    kappa = K if law == "neohookean" else lam
    stress = neo_hookean_S_mixed if law == "neohookean" else svk_S_mixed
    constraint = neo_hookean_constraint if law == "neohookean" else svk_constraint
    A0 = np.random.default_rng(2).standard_normal((2, 2))
    errs, cerrs = [], []
    for scale in (1e-3, 1e-4):
        A = scale * A0
        eps = 0.5 * (A + A.T)
        p = -kappa * np.trace(eps)                          # the linearised constraint's p_s
        F = _c(A + np.eye(2))
        S_lin = lam * np.trace(eps) * np.eye(2) + 2 * mu * eps
        S = _eval_tensor(stress(F, _c(mu), _c(p)))
        errs.append(np.linalg.norm(S - S_lin) / np.linalg.norm(S_lin))
        # the constraint's residual at the linear p_s is second order in the strain
        cerrs.append(abs(_eval_scalar(constraint(F, _c(p), _c(1 / kappa)))) / np.abs(A).max())
    assert errs[0] < 20 * 1e-3 * np.abs(A0).max()
    assert errs[1] < errs[0] / 5                             # O(strain): ~10x per decade
    assert cerrs[0] < 10 * 1e-3 * np.abs(A0).max() and cerrs[1] < cerrs[0] / 5
    # stress-free reference state
    assert np.abs(_eval_tensor(stress(_c(np.eye(2)), _c(mu), _c(0.0)))).max() < 1e-12


# --------------------------------------------------------------------------- pressure projection
def test_pressure_projection_is_the_cell_mean_deviation():
    """int (p - Pi0 p)(q - Pi0 q) by the two-rule difference equals the same integral with the cell
    means computed explicitly (DG0 projection); constants are its kernel."""
    from alefsi.fem.forms import pressure_projection
    mesh = dolfin.UnitSquareMesh(3, 2, "crossed")
    Q = dolfin.FunctionSpace(mesh, "CG", 1)
    D = dolfin.FunctionSpace(mesh, "DG", 0)
    rng = np.random.default_rng(3)
    p, q = dolfin.Function(Q), dolfin.Function(Q)
    for f in (p, q):
        f.vector().set_local(rng.standard_normal(Q.dim()))
        f.vector().apply("insert")
    dx = dolfin.dx(domain=mesh)
    got = dolfin.assemble(pressure_projection(p, q, dx))

    def mean(f):
        g = dolfin.Function(D)
        cell_int = dolfin.assemble(f * dolfin.TestFunction(D) * dx).get_local()
        area = dolfin.assemble(dolfin.TestFunction(D) * dx).get_local()
        g.vector().set_local(cell_int / area)
        g.vector().apply("insert")
        return g
    want = dolfin.assemble((p - mean(p)) * (q - mean(q)) * dx(degree=4))
    assert got == pytest.approx(want, rel=1e-12, abs=1e-14)
    assert abs(dolfin.assemble(pressure_projection(dolfin.Constant(2.0), q, dx))) < 1e-13
    assert dolfin.assemble(pressure_projection(p, p, dx)) > 0


# --------------------------------------------------------------------------- affine patch
def _patch(law, nu, F0, pin_pressure=False):
    """A static solid square with x = F0 X on its whole boundary, solved with the mixed solid
    residual of alefsi.fem.forms: (u, p_s) at the vertices."""
    from alefsi.fem.forms import Material, Measures, solid_residual
    mesh = dolfin.UnitSquareMesh(4, 3, "crossed")
    c = dolfin.Constant
    mu = 1.3
    inv_K = 3 * (1 - 2 * nu) / (2 * mu * (1 + nu))
    inv_lam = (1 - 2 * nu) / (2 * mu * nu)
    mat = Material(rho_f=c(1.0), mu_f=c(1.0), rho_s=c(1.0), mu_s=c(mu), lam_s=None, K_s=None,
                   C_I=c(36.0), law=law, form="mixed", inv_lam_s=c(inv_lam), inv_K_s=c(inv_K))
    dx = dolfin.dx(domain=mesh)
    dm = Measures(dx_f=dx, dx_s=dx, ds_in=None, ds_out=None, n_y=None, domain=mesh.ufl_domain())
    cell = mesh.ufl_cell()
    W = dolfin.FunctionSpace(mesh, dolfin.MixedElement([dolfin.VectorElement("CG", cell, 1),
                                                        dolfin.FiniteElement("CG", cell, 1)]))
    w = dolfin.Function(W)
    u, p = dolfin.split(w)
    v, q = dolfin.TestFunctions(W)
    R = solid_residual(mat, dm, u, dolfin.Constant((0.0, 0.0)), v, p, q)
    G = F0 - np.eye(2)
    data = dolfin.Expression(("g00*x[0] + g01*x[1]", "g10*x[0] + g11*x[1]"), degree=1,
                             g00=G[0, 0], g01=G[0, 1], g10=G[1, 0], g11=G[1, 1])
    bcs = [dolfin.DirichletBC(W.sub(0), data, "on_boundary")]
    if pin_pressure:              # 1/K = 0 and u given everywhere: p_s up to a constant
        bcs.append(dolfin.DirichletBC(W.sub(1), c(0.0), "near(x[0], 0) && near(x[1], 0)",
                                      "pointwise"))
    dolfin.solve(R == 0, w, bcs, J=dolfin.derivative(R, w),
                 solver_parameters={"newton_solver": {"relative_tolerance": 1e-13,
                                                      "absolute_tolerance": 1e-13}})
    uh, ph = w.split(deepcopy=True)
    X = mesh.coordinates()
    U = uh.compute_vertex_values(mesh).reshape(2, -1).T
    return U, X @ G.T, ph.compute_vertex_values(mesh), mu, inv_K, inv_lam


@pytest.mark.parametrize("law", ["neohookean", "svk"])
def test_affine_patch_is_exact(law):
    """A homogeneous finite deformation is reproduced to round-off, with the constant p_s of the
    closed form (p_s = -K (J - 1), or -lambda tr E): the projection term vanishes on constants."""
    F0 = np.array([[1.03, 0.02], [-0.01, 0.98]])
    U, U_exact, p, mu, inv_K, inv_lam = _patch(law, 0.45, F0)
    assert np.abs(U - U_exact).max() < 1e-12
    J = np.linalg.det(F0)
    p_exact = (-(J - 1) / inv_K if law == "neohookean"
               else -0.5 * np.trace(F0.T @ F0 - np.eye(2)) / inv_lam)
    assert np.abs(p - p_exact).max() < 1e-9 * abs(p_exact)


def test_incompressible_patch_is_exact():
    """nu = 0.5 (1/K = 0): an isochoric homogeneous deformation, p_s = 0 (pinned at a corner)."""
    e, g = 0.03, 0.02
    F0 = np.array([[1 + e, g], [0.0, 1 / (1 + e)]])          # det F0 = 1
    U, U_exact, p, mu, inv_K, _ = _patch("neohookean", 0.5, F0, pin_pressure=True)
    assert inv_K == 0.0
    assert np.abs(U - U_exact).max() < 1e-12
    assert np.abs(p).max() < 1e-9 * mu


# --------------------------------------------------------------------------- the channel
def _perturbation(case, numerics):
    from alefsi.fem.monolithic import MonolithicProblem
    from alefsi.perturbation.solver import PerturbationSolver
    s = MonolithicProblem(case, numerics)
    pert = PerturbationSolver(s).solve()
    return s, pert


def test_mixed_and_displacement_solids_converge_together_at_nu_045():
    """nu = 0.45: the two solids differ by discretisation error only: refining the mesh (nz and the
    solid rows together) shrinks their difference in U_Y (interior) and <P>/beta at least 2.5x per
    doubling, to below 0.2 % of U_Y and 1 % of max|<P>/beta|."""
    case = Case.paper(2.0, 1.0)
    dUY, dP1 = [], []
    for k in (1, 2, 4):
        out = {}
        for form in ("displacement", "mixed"):
            num = Numerics(mesh="structured", nz=32 * k, ny_fluid=4, ny_solid=2 * k,
                           steps_per_cycle=24, n_stations=33, solid_form=form)
            s, pert = _perturbation(case, num)
            assert (s.layout.p_s is None) == (form == "displacement")
            r1 = s.sampler.reduced(pert.w1.real, pert.w1.real, case)
            r2 = s.sampler.reduced(pert.w2, pert.w2, case)
            out[form] = (r1["UY"], r2["P"] / case.beta)
        Z = s.sampler.Z
        m = (Z > 0.15) & (Z < 0.85)
        (ud, pd), (um, pm) = out["displacement"], out["mixed"]
        dUY.append(np.sqrt(np.mean((ud - um)[m] ** 2)) / np.sqrt(np.mean(um[m] ** 2)))
        dP1.append(np.sqrt(np.mean((pd - pm) ** 2)) / np.abs(pm).max())
    assert dUY[1] < dUY[0] / 2.5 and dUY[2] < dUY[1] / 2.5, dUY
    assert dP1[1] < dP1[0] / 2.5 and dP1[2] < dP1[1] / 2.5, dP1
    assert dUY[2] < 2e-3 and dP1[2] < 1e-2, (dUY, dP1)


def test_incompressible_limit_is_continuous_and_linear_in_1_minus_2nu():
    """A fixed device (G fixed): the SI deflection and mean pressure at nu -> 1/2 approach those at
    nu = 1/2 linearly in 1 - 2 nu (1/K is): the differences at 0.499 and 0.4999 are in ratio 10
    (the layer's Winkler compliance C_W ~ 1 - 2 nu, docs/solid.md), and nu = 1/2 itself is finite."""
    res = {}
    for nu in (0.499, 0.4999, 0.5):
        case = Case.from_physical(PhysicalCase(nu=nu, **DEVICE))
        s, pert = _perturbation(case, preset("tiny"))
        assert s.mat.form == "mixed"
        uy, _ = s.sampler.interface(pert.w1.real)
        res[nu] = (uy * case.si_units.length, s.sampler.pressure(pert.w2) * case.si_units.stress)
    for k in (0, 1):
        ref = res[0.5][k]
        assert np.all(np.isfinite(ref)) and np.abs(ref).max() > 0
        d1, d2 = (np.abs(res[nu][k] - ref).max() for nu in (0.499, 0.4999))
        assert 8.0 < d1 / d2 < 12.0, (k, d1, d2)
        assert d2 < 0.05 * np.abs(ref).max()


def test_every_method_at_nu_half(tmp_path):
    """nu = 0.5 with the time domain, the perturbation method and harmonic balance: finite results,
    the summary says why there is no theory, the validity says `poisson` outside; the three agree
    on the SI mean pressure to the time domain's O(dt) and O(beta^2) (tiny mesh)."""
    from alefsi.harmonic.run import simulate_harmonic_balance
    from alefsi.perturbation.run import simulate_perturbation
    from alefsi.timedomain.loop import simulate
    case = Case.from_physical(PhysicalCase(nu=0.5, **DEVICE))
    num = preset("tiny")
    runs = {"time": simulate(case, num, out=tmp_path / "t", quiet=True),
            "perturbation": simulate_perturbation(case, num, out=tmp_path / "p", quiet=True),
            "harmonic-balance": simulate_harmonic_balance(case, num, out=tmp_path / "h", quiet=True)}
    P = {}
    for name, r in runs.items():
        s = r.summary
        assert np.all(np.isfinite(r.P1_sim)) and np.all(np.isfinite(r.UY_T0)), name
        assert "nu = 0.5" in s["rmse"]["error"], name
        assert any(c["code"] == "poisson" and c["severity"] == "outside"
                   for c in s["validity"]["checks"]), name
        assert s["case"]["lambda_s"] is None and s["case"]["compliance_scale"].startswith("b0/G")
        P[name] = np.asarray(s["si"]["P_mean_Pa"])
    scale = np.abs(P["perturbation"]).max()
    assert np.abs(P["harmonic-balance"] - P["perturbation"]).max() < 0.01 * scale
    assert np.abs(P["time"] - P["perturbation"]).max() < 0.2 * scale


def test_time_levels_of_the_mixed_layout_round_trip():
    """The checkpoint order covers (v, p, p_s) once per vertex and component."""
    from alefsi.timedomain.solver import FSISolver
    case = Case.from_dimensionless(2.0, 1.0, nu=0.4999)
    s = FSISolver(case, preset("tiny"))
    assert s.layout.p_s is not None and s.W.num_sub_spaces() == 3
    rng = np.random.default_rng(5)
    for f in s.levels.functions.values():
        f.vector().set_local(rng.standard_normal(f.vector().local_size()))
        f.vector().apply("insert")
    state = s.levels.get_state()
    g = s.levels.global_state(state)
    assert sorted(s.levels.order()["vp"]) == list(range(s.W.dim()))
    back = s.levels.local_state(g)
    assert all(np.array_equal(back[k], state[k]) for k in state)


# --------------------------------------------------------------------------- choices, refusals, keys
def test_solid_form_choice_and_refusals():
    num = Numerics()
    assert num.solid_form == "auto"
    assert [num.solid_form_for(nu) for nu in (0.3, 0.45, 0.47, 0.48, 0.4999, 0.5)] == \
        ["displacement"] * 3 + ["mixed"] * 3
    assert Numerics(solid_form="mixed").solid_form_for(0.45) == "mixed"
    with pytest.raises(InputError, match="displacement cannot take nu = 0.5"):
        Numerics(solid_form="displacement").solid_form_for(0.5)
    with pytest.raises(InputError, match="svk needs nu > 0"):
        Numerics(solid_form="mixed", solid="svk").solid_form_for(0.0)
    with pytest.raises(InputError, match="solid_form"):
        Numerics(solid_form="incompressible")
    with pytest.raises(ParameterError, match="nu"):
        PhysicalCase(nu=0.51, **DEVICE)
    with pytest.raises(InputError, match="physical units"):
        Case.from_dimensionless(2.0, 1.0, nu=0.5)
    case = Case.from_physical(PhysicalCase(nu=0.5, **DEVICE))
    assert case.inv_K_s == 0.0 and case.inv_lambda_s == 0.0 and math.isinf(case.K_s)
    assert case.groups.incompressible and math.isnan(case.groups.theta)
    # the displacement scale there is b0 p0/G (theory.params.compliance_scale)
    assert case.beta * case.h0 == pytest.approx(case.b0 * case.p0 / case.mu_s, rel=1e-12)


def test_cli_nu_range(tmp_path):
    from alefsi.cli import main
    dev = ["--h0", "45e-6", "--b0", "45e-6", "--l", "1.4504e-3", "--E", "0.59e6", "--rho-f", "13204",
           "--mu-f", "0.12", "--omega", "17951.94", "--p0", "7584.3"]
    assert main(["simulate", *dev, "--nu", "0.51", "--out", str(tmp_path / "a")]) == 2
    assert main(["simulate", "--Wo", "2", "--gamma", "1", "--nu", "0.5",
                 "--out", str(tmp_path / "b")]) == 2
    assert main(["simulate", *dev, "--nu", "0.5", "--solid-form", "displacement", "--preset", "tiny",
                 "--out", str(tmp_path / "c")]) == 2
    assert not (tmp_path / "c" / "run.json").exists()         # refused before anything is written


def test_run_key_follows_the_resolved_form():
    from alefsi.output.rundir import run_key
    c45, c49 = Case.paper(2.0, 1.0), Case.from_dimensionless(2.0, 1.0, nu=0.49)
    auto, disp, mixed = Numerics(), Numerics(solid_form="displacement"), Numerics(solid_form="mixed")
    assert run_key(c45, auto) == run_key(c45, disp) != run_key(c45, mixed)
    assert run_key(c49, auto) == run_key(c49, mixed) != run_key(c49, disp)


def test_poisson_message_does_not_blame_a_mixed_fem():
    from alefsi.config.validate import pre_run_checks
    case = Case.from_dimensionless(1.0, 1.0, nu=0.48)
    checks = {c.code: c for c in pre_run_checks(case, preset("fast"))}
    assert "does not lock" in checks["poisson"].message and "locking" not in checks
    checks = {c.code: c for c in pre_run_checks(case, preset("fast", solid_form="displacement"))}
    assert "locks" in checks["poisson"].message and checks["locking"].severity == "caution"
    assert "locking" not in {c.code for c in pre_run_checks(Case.paper(1.0, 1.0), preset("fast"))}


def test_theory_initial_state_near_the_limit_is_the_rigid_channel():
    """init="theory" above nu = 0.49: the foundation model's U_Z ~ 1/(1 - 2 nu) would shift the wall
    by ~0.6 h0 at nu = 0.4999 ((gamma, Wo) = (1, 2); the FEM's deflection is ~0.01 h0, and the fast
    time domain's first step failed from that state); the rigid-channel limit instead: no
    displacement, the pressure 1 - Z along the channel."""
    import theory
    from alefsi.timedomain.initial import set_theory_state
    from alefsi.timedomain.solver import FSISolver
    case = Case.from_dimensionless(2.0, 1.0, nu=0.4999)
    d = case.groups
    th = theory.primary(d.Wo, d.gamma, d.theta, d.vartheta, uz_shear=d.uz_shear, uz_grad=d.uz_grad)
    assert case.beta * np.abs(th.UZ0a).max() > 0.3                 # in h0: the state it replaces
    s = FSISolver(case, preset("tiny"))
    assert "rigid" in set_theory_state(s)
    assert np.abs(s.uhat.vector().get_local()).max() == 0.0
    assert s.min_det_F()[0] == pytest.approx(1.0)
    smp = s.channel.sampler(s.layout, 33)
    P = smp.pressure(s.vp.vector().get_local()) / case.p0
    assert np.abs(P - (1 - smp.Z)).max() < 1e-2
    assert "rigid" not in set_theory_state(FSISolver(Case.paper(2.0, 1.0), preset("tiny")))


def test_mixed_svk_and_neo_hookean_converge_to_one_linear_response():
    """At rest both mixed laws linearise to the same elasticity (same Lame constants), but their
    pressures differ (p_s = -K tr eps against -lambda tr eps), so the projection term perturbs them
    differently: the first-order states differ by discretisation error only, which falls >= 2.5x per
    mesh doubling (nu = 0.4999; measured ~5x in the interior)."""
    case = Case.from_dimensionless(2.0, 1.0, nu=0.4999)
    diffs = []
    for k in (1, 2, 4):
        uy = {}
        for law in ("neohookean", "svk"):
            num = Numerics(mesh="structured", nz=32 * k, ny_fluid=4, ny_solid=2 * k,
                           steps_per_cycle=24, n_stations=33, solid=law, solid_form="mixed")
            s, pert = _perturbation(case, num)
            uy[law] = s.sampler.interface(pert.w1.real)[0]
        Z = s.sampler.Z
        m = (Z > 0.15) & (Z < 0.85)
        a, b = uy["neohookean"], uy["svk"]
        diffs.append(np.sqrt(np.mean((a - b)[m] ** 2)) / np.sqrt(np.mean(a[m] ** 2)))
    assert diffs[1] < diffs[0] / 2.5 and diffs[2] < diffs[1] / 2.5, diffs
    assert diffs[2] < 5e-3, diffs
