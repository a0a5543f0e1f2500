"""The time-spectral harmonic balance (issue 19): the spectral pieces exactly, the preconditioner as
the exact inverse of the block-circulant operator, the Jacobian against finite differences of the
block residual, the beta -> 0 limit against the independent perturbation FEM, a Newton failure's
error, and the reduced outputs.  Tiny meshes."""
import math

import numpy as np
import pytest
import scipy.sparse as sp

from alefsi.harmonic.balance import (
    BlockCirculantPreconditioner,
    change_harmonics,
    fourier_coefficients,
    phases,
    spectral_derivative_matrix,
    trig_interpolate,
)


def trig_poly(K, rng):
    """A random real trig polynomial of degree K: f(T), f'(T)."""
    a, b = rng.standard_normal(K + 1), rng.standard_normal(K + 1)
    k = np.arange(K + 1)
    f = lambda T: np.cos(np.outer(T, k)) @ a + np.sin(np.outer(T, k)) @ b
    df = lambda T: (-np.sin(np.outer(T, k)) * k) @ a + (np.cos(np.outer(T, k)) * k) @ b
    return f, df


@pytest.mark.parametrize("K", [1, 2, 3, 5, 8])
def test_spectral_derivative_is_exact_for_trig_polynomials_of_degree_K(K):
    rng = np.random.default_rng(K)
    T, D = phases(K), spectral_derivative_matrix(2 * K + 1)
    f, df = trig_poly(K, rng)
    assert np.abs(D @ f(T) - df(T)).max() < 1e-12 * np.abs(df(T)).max()
    # degree K + 1 is not resolved on 2K + 1 phases (aliasing): D is not exact there
    g, dg = trig_poly(K + 1, rng)
    assert np.abs(D @ g(T) - dg(T)).max() > 1e-3
    with pytest.raises(ValueError):
        spectral_derivative_matrix(2 * K)


def test_fourier_coefficients_and_interpolation():
    rng = np.random.default_rng(1)
    K = 3
    f, _ = trig_poly(K, rng)
    T = phases(K)
    X = np.column_stack([f(T), 2 * f(T)])
    t = np.linspace(0, 2 * math.pi, 37)
    assert np.allclose(trig_interpolate(X, t)[:, 0], f(t), atol=1e-12)
    c = fourier_coefficients(X)
    tt = np.linspace(0, 2 * math.pi, 1000, endpoint=False)
    assert c[0, 0].real == pytest.approx(f(tt).mean(), abs=1e-12)
    A1 = 2 * np.mean(f(tt) * np.exp(-1j * tt))                 # f ~ Re[A1 e^{iT}] + ...
    assert abs(2 * c[1, 0] - A1) < 1e-12


def test_preconditioner_is_the_exact_inverse_of_the_block_circulant_operator():
    """I x A + D x B assembled explicitly (Kronecker products) on 2K+1 phases, with Dirichlet-like
    identity rows of A (zero rows of B) eliminated by the preconditioner."""
    rng = np.random.default_rng(2)
    n, K = 40, 2
    N = 2 * K + 1
    A = sp.random(n, n, density=0.2, random_state=3) + 5 * sp.eye(n)
    B = sp.random(n, n, density=0.2, random_state=4)
    fixed = np.array([0, 7, 19])
    A, B = A.tolil(), B.tolil()
    for i in fixed:
        A[i, :] = 0
        A[i, i] = 1.0
        B[i, :] = 0
    A, B = A.tocsr(), B.tocsr()
    J = sp.kron(sp.eye(N), A) + sp.kron(sp.csr_matrix(spectral_derivative_matrix(N)), B)
    P = BlockCirculantPreconditioner(A, B, K, fixed=fixed)
    X = rng.standard_normal((N, n))
    Y = (J @ X.ravel()).reshape(N, n)
    assert np.abs(P.solve(Y) - X).max() < 1e-11 * np.abs(X).max()
    assert np.abs((J @ P.solve(X).ravel()).reshape(N, n) - X).max() < 1e-11 * np.abs(X).max()


def test_change_harmonics_pads_and_cuts_a_trig_polynomial():
    rng = np.random.default_rng(8)
    f, _ = trig_poly(2, rng)
    X = f(phases(2))[:, None]
    up = change_harmonics(X, 4)                       # padded: the same polynomial on 9 phases
    assert up.shape == (9, 1) and np.abs(up[:, 0] - f(phases(4))).max() < 1e-12
    down = change_harmonics(up, 1)                    # cut: harmonics 0 and 1 of it
    c, cd = fourier_coefficients(up), fourier_coefficients(down)
    assert down.shape == (3, 1) and np.abs(cd[:2] - c[:2]).max() < 1e-12


# --------------------------------------------------------------------------- with dolfin
dolfin = pytest.importorskip("dolfin")

from alefsi.case import Case, preset  # noqa: E402
from alefsi.harmonic.balance import (  # noqa: E402
    HarmonicBalance,
    HarmonicBalanceError,
    reduce_periodic,
    solve_periodic,
)
from alefsi.fem.monolithic import MonolithicProblem  # noqa: E402
from alefsi.harmonic.run import simulate_harmonic_balance  # noqa: E402
from alefsi.perturbation.run import simulate_perturbation  # noqa: E402


@pytest.fixture(scope="module")
def tiny_problem():
    case = Case.from_dimensionless(2.0, 1.0, beta=0.03)
    num = preset("tiny")
    return case, num, MonolithicProblem(case, num)


def test_jacobian_is_the_derivative_of_the_block_residual(tiny_problem):
    case, num, pb = tiny_problem
    hb = HarmonicBalance(pb, 2, oversample=1)
    W = hb.perturbation_guess(case.p0)
    rng = np.random.default_rng(5)
    X = rng.standard_normal(W.shape) * np.abs(W).max() * 1e-3
    blocks = hb.jacobian_blocks(W, case.p0)
    h = 1e-3
    fd = (hb.residual(W + h * X, case.p0) - hb.residual(W - h * X, case.p0)) / (2 * h)
    JX = hb.jacobian_apply(blocks, X)
    assert np.linalg.norm(JX - fd) < 1e-6 * np.linalg.norm(JX)


def test_rest_preconditioner_modes_are_the_perturbation_operators(tiny_problem):
    """At rest the k = 1 mode of the preconditioner solves the perturbation's first-order problem:
    its guess's first harmonic is the perturbation FEM's w1."""
    case, num, pb = tiny_problem
    hb = HarmonicBalance(pb, 1, oversample=1)
    W = hb.perturbation_guess(case.p0)
    res, *_ = reduce_periodic(type("S", (), {"W": W, "K": 1})(), pb, num.steps_per_cycle)
    pt = simulate_perturbation(case, num, quiet=True, compare=False, problem=pb)
    assert np.abs(res.P0_sim - pt.P0_sim).max() < 1e-10
    assert np.abs(res.P1_sim - pt.P1_sim).max() < 1e-8 * np.abs(pt.P1_sim).max()


@pytest.mark.parametrize("backflow,K,oversample,bound", [(False, 2, 1, 1e-6), (True, 5, 1, 1e-3),
                                                         (True, 1, 2, 1e-4)])
def test_small_beta_limit_is_the_perturbation_fem(backflow, K, oversample, bound):
    """beta = 1e-4: <P>/beta and P0 equal the perturbation FEM (same mesh, forms, tau_M).  Without
    the outlet backflow term the collocation HB with K >= 2 is exact to O(beta) (measured 1e-8).
    The backflow term Min(a.n, 0) v is not smooth in T: its odd harmonics alias onto the cycle mean
    on an odd number of phases, so collocation (oversample 1) converges only algebraically in K
    (measured 4e-5 at K = 5, 5e-3 at K = 1); on an even number of quadrature phases (oversample 2)
    that aliasing is absent and K = 1 is enough (measured 6e-6)."""
    case = Case.from_dimensionless(2.0, 1.0, beta=1e-4)
    num = preset("tiny", backflow=backflow)
    pt = simulate_perturbation(case, num, quiet=True, compare=False)
    hb = simulate_harmonic_balance(case, num.with_(harmonics=K, hb_oversample=oversample), quiet=True,
                                   compare=False)
    m = np.abs(pt.P1_sim).max()
    assert np.abs(hb.P1_sim - pt.P1_sim).max() < bound * m
    assert np.abs(hb.P0_sim - pt.P0_sim).max() < bound


def test_newton_failure_raises_with_the_history(tiny_problem):
    case, num, pb = tiny_problem
    hb = HarmonicBalance(pb, 1, tol=1e-30, max_newton=2, max_continuation=2, jacobian="newton")
    with pytest.raises(HarmonicBalanceError) as err:
        hb.solve()
    e = err.value
    assert "did not converge at beta = 0.03" in str(e) and "continuation reached beta = 0 " in str(e)
    assert e.state is None                                 # no continuation step converged
    assert e.details.count("failed at beta") == 3 and "residuals (of the load)" in e.details
    assert len(e.record["failed_attempts"]) == 3          # the direct try + 2 continuation steps
    assert all(len(t["residuals"]) >= 2 for t in e.record["failed_attempts"])
    with pytest.raises(ValueError):
        HarmonicBalance(pb, 0)


def test_outputs_are_the_phases_reduced(tmp_path, tiny_problem):
    """The mean and the first harmonic are the DFT of the phase samples (exact for the trig
    polynomial), the T = 0 values the phase T_0 sample; a run folder like the other methods'."""
    import json
    case, num, pb = tiny_problem
    res = simulate_harmonic_balance(case, num.with_(harmonics=2), quiet=True, compare=False, problem=pb,
                                    out=tmp_path / "hb")
    s = json.loads((tmp_path / "hb" / "summary.json").read_text())
    assert s["method"] == "harmonic-balance" and s["harmonics"] == 2
    state, _ = solve_periodic(case, num, K=2, problem=pb)
    S = np.array([pb.sample(w)["P"] for w in state.W])
    assert np.allclose(res.P1_sim, S.mean(axis=0) / case.beta, atol=1e-9)
    assert np.allclose(res.P0_sim, 2 * np.mean(S * np.exp(-1j * state.T)[:, None], axis=0), atol=1e-9)
    UY0 = pb.sample(state.W[0])["UY"]
    assert np.allclose(res.UY_T0, UY0, atol=1e-9)
    assert np.allclose(s["P_harmonics_re"][1], res.P0_sim.real, atol=1e-12)
    conv = s["convergence"]
    assert conv["final_residual"] <= conv["atol"] and conv["newton_iterations"] >= 1


def test_oversampled_jacobian_and_projection(tiny_problem):
    """Oversampled residual (M = 3N quadrature phases): the projection keeps a trig polynomial of
    degree K, and the Jacobian is the derivative of that residual."""
    case, num, pb = tiny_problem
    hb = HarmonicBalance(pb, 2, oversample=3)
    rng = np.random.default_rng(6)
    X = rng.standard_normal((hb.N, 4))
    assert np.allclose(hb.Pq @ (hb.Iq @ X), X, atol=1e-12)
    W = hb.perturbation_guess(case.p0)
    X = rng.standard_normal(W.shape) * np.abs(W).max() * 1e-3
    h = 1e-3
    fd = (hb.residual(W + h * X, case.p0) - hb.residual(W - h * X, case.p0)) / (2 * h)
    JX = hb.jacobian_apply(hb.jacobian_blocks(W, case.p0), X)
    assert np.linalg.norm(JX - fd) < 1e-6 * np.linalg.norm(JX)


@pytest.mark.parametrize("jacobian", ["chord", "frozen", "newton", "auto"])
def test_every_newton_variant_converges_to_the_same_state(jacobian, tiny_problem):
    case, num, pb = tiny_problem
    ref, _ = solve_periodic(case, num, K=2, problem=pb, jacobian="newton")
    st, _ = solve_periodic(case, num, K=2, problem=pb, jacobian=jacobian)
    assert st.record["final_residual"] <= st.record["atol"]
    assert np.abs(st.W - ref.W).max() < 1e-7 * np.abs(ref.W).max()


def test_preconditioner_inverts_the_fem_block_circulant_operator(tiny_problem):
    """On the FEM's rest operators (rows treated): Jbar^{-1} (I x A' + D x B') X = X."""
    case, num, pb = tiny_problem
    hb = HarmonicBalance(pb, 2)
    A0, B0, _ = pb.rest_operators()
    A, B = hb._row_treated(A0, B0)
    J = sp.kron(sp.eye(hb.N), A) + sp.kron(sp.csr_matrix(hb.D), B)
    X = np.random.default_rng(7).standard_normal((hb.N, pb.dim))
    Y = hb.preconditioner().solve((J @ X.ravel()).reshape(X.shape))
    assert np.abs(Y - X).max() < 1e-8 * np.abs(X).max()


def test_continuation_reaches_the_direct_solution():
    """Newton limited to 2 iterations fails from the perturbation guess at beta = 0.1; the load
    continuation (rescaled predictor) reaches the state of an unrestricted solve."""
    case = Case.from_dimensionless(2.0, 1.0, beta=0.1)
    num = preset("tiny")
    pb = MonolithicProblem(case, num)
    ref = HarmonicBalance(pb, 2, jacobian="newton").solve()
    st = HarmonicBalance(pb, 2, jacobian="newton", max_newton=2).solve()
    rec = st.record
    assert len(rec["steps"]) >= 2 and rec["failed_attempts"][0]["start"] == "perturbation guess"
    assert np.abs(st.W - ref.W).max() < 1e-7 * np.abs(ref.W).max()


def test_run_cache_grids_by_method(tmp_path):
    """A figure's harmonic-balance grid (Fig. 15) is its own cache entry beside the perturbation
    grid of the same cases (the perturbation key unchanged: no method field), and at small beta its
    rows are the perturbation FEM's: the O(beta) answer is the limit of the finite-amplitude one."""
    from alefsi.pipeline.runcache import RunCache
    runs = RunCache(tmp_path, preset="tiny", progress=False)
    kw = dict(Wos=[2.0], gammas=[1.0], beta=1e-3)
    f_pt, f_hb = runs.grid_folder(**kw), runs.grid_folder(method="harmonic-balance", **kw)
    assert f_pt != f_hb and f_pt.name.startswith("perturbation_grid_")
    assert f_hb.name.startswith("harmonic_balance_grid_")
    (pt,), (hb,) = runs.grid(**kw), runs.grid(method="harmonic-balance", **kw)
    assert (f_pt / "sweep.csv").exists() and (f_hb / "sweep.csv").exists()
    assert hb["max_P1_sim"] == pytest.approx(pt["max_P1_sim"], rel=1e-2)
    assert hb["Q1_sim"] == pytest.approx(pt["Q1_sim"], rel=1e-2)
    assert hb["max_P1_theory"] == pt["max_P1_theory"]           # the theory does not see beta
    assert hb["rmse_P0"] == pytest.approx(pt["rmse_P0"], rel=0.05)


def test_time_domain_from_the_periodic_state_converges_to_it_at_second_order():
    """BDF2 started from the harmonic-balance state (--init harmonic-balance), tau_M's step held at T/40 as
    the HB's (--stab-steps-per-cycle): the difference of <P>/beta and of the first harmonic from
    the HB falls at the scheme's order 2 under 20 -> 40 -> 80 steps/cycle (measured 1.87, 1.95), and
    the start is periodic up to the scheme's error."""
    from alefsi.case import Case, preset
    from alefsi.pipeline import methods
    case = Case.from_dimensionless(2.0, 1.0, beta=0.03)
    tight = dict(scheme="bdf2", newton="reuse-lu", coupling_rtol=1e-7, inner_rtol=1e-3)
    hb = methods.run("harmonic-balance", case, preset("tiny", steps_per_cycle=40), quiet=True,
                     compare=False)
    d1, d0, change = [], [], []
    for n in (20, 40, 80):
        td = methods.run("time", case, preset("tiny", steps_per_cycle=n, stab_steps_per_cycle=40,
                                              init="harmonic-balance", cycles=2, stop_tol=None, **tight),
                         quiet=True, compare=False)
        d1.append(np.sqrt(np.mean((td.P1_sim - hb.P1_sim) ** 2)))
        d0.append(np.sqrt(np.mean(np.abs(td.P0_sim - hb.P0_sim) ** 2)))
        change.append(td.summary["cycle_change_P"][-1])
    rate1, rate0 = np.log2(np.array(d1[:-1]) / d1[1:]), np.log2(np.array(d0[:-1]) / d0[1:])
    assert np.all((rate1 > 1.6) & (rate1 < 2.6)), (d1, rate1)
    assert np.all((rate0 > 1.6) & (rate0 < 2.6)), (d0, rate0)
    assert d1[-1] < 2e-3 * np.abs(hb.P1_sim).max()            # and toward the HB, not elsewhere
    # started on the periodic state: what is left of a transient is the scheme's own error (it falls
    # with dt^2 too: measured 3.1e-3, 8.4e-4, 2.2e-4 p0), not a wrong start
    assert change[2] < change[0] / 8, change


# --------------------------------------------------------------------------- issue 26
@pytest.fixture(scope="module")
def tiny_large():
    """beta = 0.1 on the tiny mesh: with 2 Newton iterations allowed, the perturbation guess fails
    and the amplitude continuation takes over (test_continuation_reaches_the_direct_solution)."""
    case = Case.from_dimensionless(2.0, 1.0, beta=0.1)
    num = preset("tiny", harmonics=2, hb_jacobian="newton", hb_max_newton=2)
    return case, num, MonolithicProblem(case, num)


def _steps_made(rec):
    """Newton steps of every attempt, converged or not (one residual per step after the first)."""
    return (sum(len(s["residuals"]) - 1 for s in rec["steps"])
            + sum(len(t["residuals"]) - 1 for t in rec["failed_attempts"]))


def test_progress_one_line_per_newton_and_continuation_step_on_stderr(tmp_path, capsys, tiny_large):
    import json
    case, num, pb = tiny_large
    simulate_harmonic_balance(case, num, compare=False, problem=pb, out=tmp_path / "hb")
    out, err = capsys.readouterr()
    rec = json.loads((tmp_path / "hb" / "summary.json").read_text())["convergence"]
    lines = [ln for ln in err.splitlines() if ln.startswith("  harmonic balance K=2: beta ")]
    newton = [ln for ln in lines if ": Newton " in ln]
    assert len(newton) == _steps_made(rec) and len(rec["steps"]) >= 2
    assert len([ln for ln in lines if "continuation step" in ln and "converged" in ln]) == \
        len(rec["steps"])
    # the beta of each line: the continuation's fractions of beta = 0.1, the last one the case's
    betas = [float(ln.split("beta ")[1].split()[0].rstrip(":")) for ln in newton]
    assert min(betas) < 0.1 and betas[-1] == pytest.approx(0.1)
    assert all("of the load" in ln and "GMRES" in ln and ln.rstrip().endswith(" s") for ln in newton)
    assert "harmonic balance K=2: beta" not in out                 # stdout: the result
    log = (tmp_path / "hb" / "run.log").read_text()
    assert all(ln in log for ln in lines)
    simulate_harmonic_balance(case, num, compare=False, problem=pb, quiet=True)
    assert "harmonic balance K=2: beta" not in capsys.readouterr().err


def test_progress_heartbeat_inside_a_long_linear_solve(tiny_problem):
    """heartbeat = 0: a line at every GMRES iteration and Jacobian phase (what a long solve prints
    at least every `heartbeat` seconds)."""
    case, num, pb = tiny_problem
    lines = []
    st = HarmonicBalance(pb, 2, jacobian="newton", progress=lines.append, heartbeat=0.0).solve()
    gm = [ln for ln in lines if "GMRES" in ln and "relative residual" in ln]
    assert len(gm) == st.record["gmres_iterations"] > 0
    assert len([ln for ln in lines if "assembling the Jacobians" in ln]) == st.record["counts"]["jacobians"]


def test_time_budget_stops_the_solve_with_a_clear_error(tiny_large):
    """hb_max_time: a solve that runs longer stops with BudgetExceeded (a HarmonicBalanceError that
    the continuation does not swallow), naming the budget and the beta being solved."""
    from alefsi.harmonic.balance import BudgetExceeded
    case, num, pb = tiny_large
    with pytest.raises(BudgetExceeded) as err:
        solve_periodic(case, num, K=2, problem=pb, **num.with_(hb_max_time=1e-6).hb_options())
    assert "time budget of 1e-06 s" in str(err.value) and "beta = 0.1" in str(err.value)
    assert isinstance(err.value, HarmonicBalanceError)
    # no budget (0), the default Newton: the same case converges
    st, _ = solve_periodic(case, num, K=2, problem=pb, **preset("tiny").hb_options())
    assert st.record["final_residual"] <= st.record["atol"]


def test_time_budget_is_a_validated_field_with_a_flag_in_the_run_key():
    from alefsi.cli.simulate import flag_of
    from alefsi.errors import InputError
    from alefsi.output.rundir import run_key
    assert flag_of()["hb_max_time"] == "--hb-max-time"
    with pytest.raises(InputError, match="hb_max_time"):
        preset("tiny", hb_max_time=-1.0)
    case = Case.from_dimensionless(2.0, 1.0, beta=0.1)
    keys = {run_key(case, preset("tiny", hb_max_time=t), "harmonic-balance") for t in (0.0, 60.0)}
    assert len(keys) == 2
    assert preset("tiny", hb_max_time=60.0).as_dict()["hb_max_time"] == 60.0      # run.json


def test_a_failure_is_short_on_screen_and_whole_in_run_log(tmp_path, capsys, tiny_large):
    """The continuation gives up (2 Newton iterations, 2 continuation steps at beta = 0.1): one
    message of at most 800 characters naming the beta asked for and reached, what to try and
    run.log; run.log holds every attempt's residual history."""
    case, num, pb = tiny_large
    out = tmp_path / "hb"
    with pytest.raises(HarmonicBalanceError) as err:
        simulate_harmonic_balance(case, num.with_(hb_max_continuation=2), compare=False, problem=pb,
                                  out=out, quiet=True)
    e = err.value
    msg = str(e)
    assert len(msg) <= 800 - len("alefsi: simulation failed: ") and "\n" not in msg
    r = e.record["reached"]                  # the first step (0.5) fails, its half converges
    assert r == 0.25 and "did not converge at beta = 0.1: continuation reached beta = 0.025 " \
        "(0.25 of it)" in msg
    assert "--harmonics 3" in msg and "--hb-max-continuation" in msg
    # the history's place: run.log beside the state file, whose whole path is said (one path)
    assert f"--hb-init-state {out / 'periodic_state.npz'}" in msg and "run.log beside it" in msg
    assert e.state is not None and e.state.p_amp == pytest.approx(0.25 * case.p0)
    log = (out / "run.log").read_text()
    n_failed = len(e.record["failed_attempts"])
    assert n_failed == 2 and log.count("failed at beta") == n_failed
    assert "converged at beta 0.025" in log and "Traceback" not in log


def test_the_command_prints_a_short_failure_and_exits_1(tmp_path, capsys):
    from alefsi.cli import main
    code = main(["simulate", "--Wo", "2", "--gamma", "1", "--beta", "0.1", "--preset", "tiny",
                 "--method", "harmonic-balance", "--hb-max-time", "1e-6", "--quiet",
                 "--out", str(tmp_path / "run")])
    lines = [ln for ln in capsys.readouterr().err.splitlines() if "warning" not in ln]
    assert code == 1 and len(lines) == 1 and lines[0].startswith("alefsi: simulation failed: ")
    err = lines[0]
    assert len(err) <= 800 and "time budget" in err and "beta = 0.1" in err
    assert "--hb-max-time" in err and "run.log" in err


def _state_file(path):
    import json
    with np.load(path, allow_pickle=False) as z:
        return z["W"], json.loads(str(z["meta"]))


def test_the_last_converged_state_is_kept_and_a_run_goes_on_from_it(tmp_path, tiny_large):
    """A failed continuation (at 0.25 of beta = 0.1) leaves RUN/periodic_state.npz: the phases it
    reached; a run started from it (--hb-init-state) goes on from that amplitude (no perturbation
    guess) to the state a direct solve finds; a finished run keeps its own state too, and a run
    started from that one at the same beta needs at most one Newton step."""
    case, num, pb = tiny_large
    with pytest.raises(HarmonicBalanceError) as err:
        simulate_harmonic_balance(case, num.with_(hb_max_continuation=2), compare=False, problem=pb,
                                  out=tmp_path / "failed", quiet=True)
    f = tmp_path / "failed" / "periodic_state.npz"
    assert f"--hb-init-state {f}" in str(err.value)
    W, meta = _state_file(f)
    assert np.array_equal(W, err.value.state.W) and W.shape == (5, pb.dim)
    assert meta["fraction"] == 0.25 and meta["beta"] == pytest.approx(0.025) and meta["K"] == 2
    ref, _ = solve_periodic(case, num, K=2, problem=pb, jacobian="newton", max_newton=15)
    res = simulate_harmonic_balance(case, num.with_(hb_init_state=str(f)), compare=False, problem=pb,
                                    out=tmp_path / "resumed", quiet=True)
    rec = res.summary["convergence"]
    assert rec["steps"][0]["p_amp"] == pytest.approx(0.25 * case.p0)    # from the file's amplitude
    assert not any(t["start"] == "perturbation guess" for t in rec["failed_attempts"])
    W2, meta2 = _state_file(tmp_path / "resumed" / "periodic_state.npz")
    assert meta2["fraction"] == 1.0 and np.abs(W2 - ref.W).max() < 1e-7 * np.abs(ref.W).max()
    again = simulate_harmonic_balance(case, num.with_(hb_init_state=str(tmp_path / "resumed" /
                                                                         "periodic_state.npz")),
                                      compare=False, problem=pb, quiet=True)
    assert again.summary["convergence"]["newton_iterations"] <= 1


def test_a_state_of_another_K_or_beta_starts_a_run(tmp_path, tiny_problem):
    """The state of beta = 0.03 with K = 2 starts K = 3 at beta = 0.06 (padded, rescaled): the same
    state as from the perturbation guess."""
    case, num, pb = tiny_problem
    simulate_harmonic_balance(case, num.with_(harmonics=2), compare=False, problem=pb,
                              out=tmp_path / "a", quiet=True)
    big = Case.from_dimensionless(2.0, 1.0, beta=0.06)
    ref, _ = solve_periodic(big, num, K=3, problem=pb.for_case(big))
    st, _ = solve_periodic(big, num, K=3, problem=pb.for_case(big),
                           start=(_state_file(tmp_path / "a" / "periodic_state.npz")[0],
                                  0.5 * big.p0))             # beta 0.03 = half of 0.06
    assert np.abs(st.W - ref.W).max() < 1e-7 * np.abs(ref.W).max()


def test_a_bad_init_state_is_a_one_line_input_error(tmp_path, tiny_problem):
    """Missing, not a state, or of another mesh size: an InputError naming the flag and the file,
    before anything is written; through the command: one line, exit 2."""
    from alefsi.cli import main
    from alefsi.errors import InputError
    case, num, pb = tiny_problem
    simulate_harmonic_balance(case, num, compare=False, problem=pb, out=tmp_path / "a", quiet=True)
    good = tmp_path / "a" / "periodic_state.npz"
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    for path, word in ((tmp_path / "none.npz", "no such file"), (junk, "not a periodic state"),
                       (good, "nz = 32, this run has nz = 16")):
        with pytest.raises(InputError) as err:
            simulate_harmonic_balance(case, preset("tiny", nz=16, hb_init_state=str(path)),
                                      compare=False, out=tmp_path / "b", quiet=True)
        assert str(err.value).startswith(f"--hb-init-state {path}: ") and word in str(err.value)
        assert not (tmp_path / "b").exists()
    code = main(["simulate", "--Wo", "2", "--gamma", "1", "--preset", "tiny", "--nz", "16",
                 "--method", "harmonic-balance", "--hb-init-state", str(good), "--quiet",
                 "--out", str(tmp_path / "c")])
    assert code == 2


def test_secant_corrected_predictor_starts_closer_than_the_rescaled_state(tiny_large):
    """The continuation's predictor at s = 0.375 from the states at 0.25 and 0.3125 (beta = 0.1):
    the secant-corrected rescaling starts nearer the converged state than the rescaling alone."""
    case, num, pb = tiny_large
    hb = HarmonicBalance(pb, 2)
    p0, W = case.p0, {}
    for s, W0 in ((0.25, None), (0.3125, 0.25), (0.375, 0.3125)):
        guess = hb.perturbation_guess(s * p0) if W0 is None else hb.rescale(W[W0], s / W0)
        W[s], _ = hb.newton(guess, s * p0, 1e-10 * pb.load_norm * s)
    sec, _ = hb._predict(p0, 0.375, 0.3125, W[0.3125], (0.25, W[0.25]))
    resc, _ = HarmonicBalance(pb, 2, follow=False)._predict(p0, 0.375, 0.3125, W[0.3125],
                                                            (0.25, W[0.25]))
    err = lambda X: np.abs(X - W[0.375]).max()
    assert err(sec) < 0.5 * err(resc)


def test_the_preconditioner_follows_the_state_and_the_answer_does_not_change(tiny_large):
    """refresh_its = 0: the first Krylov step refactorises the block-circulant preconditioner from
    the phase-averaged Jacobian of its iterate (K + 1 more factorisations, a progress line); the
    converged state is the one of the rest preconditioner."""
    case, num, pb = tiny_large
    ref = HarmonicBalance(pb, 2, follow=False).solve()
    lines = []
    st = HarmonicBalance(pb, 2, refresh_its=0, progress=lines.append).solve()
    assert any("preconditioner refactorised" in ln for ln in lines)
    assert st.record["counts"]["factorisations"] > ref.record["counts"]["factorisations"]
    assert np.abs(st.W - ref.W).max() < 1e-7 * np.abs(ref.W).max()


def test_K_is_raised_from_the_decay_of_the_harmonics(monkeypatch, tiny_large):
    """hb_raise_k: above K_DECAY_BETA a default K is raised while harmonic K of P or U_Y exceeds
    DECAY_TOL of the first (here the threshold beta lowered to 0.05 so that beta = 0.1, K = 3 by default, is
    above it); a K given is kept."""
    import alefsi.harmonic.balance as hbm
    case, num, pb = tiny_large
    monkeypatch.setattr(hbm, "K_DECAY_BETA", 0.05)
    assert "K_raised" not in solve_periodic(case, num, problem=pb)[0].record    # off by default
    st, _ = solve_periodic(case, num, problem=pb, raise_k=True)
    d = hbm.harmonic_decay(st, pb)
    assert st.K > hbm.default_K(0.1) and (max(d.values()) <= hbm.DECAY_TOL or st.K == hbm.K_MAX)
    assert all(max(r["harmonic_decay"].values()) > hbm.DECAY_TOL for r in st.record["K_raised"])
    assert st.record["harmonic_decay"] == d
    fixed, _ = solve_periodic(case, num, K=3, problem=pb, raise_k=True)
    assert fixed.K == 3 and "K_raised" not in fixed.record


def test_a_guess_far_from_the_state_is_not_tried_on_the_large_amplitude_path(tiny_large,
                                                                             tiny_problem):
    """Above beta 0.05 a start whose residual exceeds the load (FAR) sends the solve to the
    continuation at once; a good start, or any start at beta <= 0.05, is tried."""
    case, num, pb = tiny_large
    hb = HarmonicBalance(pb, 2)
    atol = hb.tol * pb.load_norm
    W = hb.perturbation_guess(case.p0)
    assert hb._far(W, case.p0, atol) is None
    assert "times the load" in hb._far(1e3 * W, case.p0, atol)
    assert HarmonicBalance(pb, 2, follow=False)._far(1e3 * W, case.p0, atol) is None
    small, _, pb3 = tiny_problem
    hb3 = HarmonicBalance(pb3, 2)
    assert hb3._far(1e3 * hb3.perturbation_guess(small.p0), small.p0, atol) is None


def test_a_continuation_state_that_inverts_cells_is_not_gone_on_from(tiny_large):
    """A continuation step whose converged state has min det F <= 0 counts as failed (the
    increment halved), as the final state's check would refuse it; here the first (s = 0.5) is
    made to look inverted."""
    case, num, pb = tiny_large

    class Inverted(HarmonicBalance):
        calls = 0

        def min_det(self, W):
            Inverted.calls += 1
            return -1.0 if Inverted.calls == 1 else super().min_det(W)
    st = Inverted(pb, 2, jacobian="newton", max_newton=2).solve()
    failed = st.record["failed_attempts"]
    assert any("inverts cells" in t["error"] for t in failed)
    assert st.record["steps"][0]["p_amp"] < 0.5 * case.p0          # the halved increment went on
