"""Crash safety and failure handling of the time loop (issue 6), on the `tiny` preset.

- det F of the mesh map and the NaN/Inf check, against closed forms;
- a failed step is redone with sub-steps: steps before it are bit-identical to an undisturbed run,
  the recovered run differs by much less than the time-discretisation error;
- a step that cannot be recovered: clear error, partial series and the last good state on disk;
- SIGKILL mid-cycle, `alefsi simulate --resume DIR`: the same reduced outputs as an uninterrupted
  run, bit for bit (faithful BE path and the fast path with kept LU factors).
"""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

dolfin = pytest.importorskip("dolfin")

import alefsi  # noqa: E402
from alefsi.case import Case, preset  # noqa: E402
from alefsi.errors import CheckpointError  # noqa: E402
from alefsi.output.rundir import read_run_input  # noqa: E402
from alefsi.timedomain.checkpoint import load_checkpoint  # noqa: E402
from alefsi.timedomain.solver import FSISolver, SolverError  # noqa: E402

pytestmark = pytest.mark.dolfin
CASE = Case.paper(2.0, 1.0)
ALEFSI = str(Path(sys.executable).parent / "alefsi")


def _set_uhat(solver, fn):
    """uhat(y) = fn(y) at every vertex (P1: exact)."""
    import dolfin as df
    v2d = df.vertex_to_dof_map(solver.Vm).reshape(-1, 2)
    y = solver.cm.mesh.coordinates()
    x = solver.uhat.vector().get_local()
    x[v2d] = fn(y)
    solver.uhat.vector().set_local(x)
    solver.uhat.vector().apply("insert")


def test_det_F_affine_map_and_inversion_and_nan_detected():
    solver = FSISolver(CASE, preset("tiny"))
    assert solver.check_state(0, 0.0, []) == pytest.approx(1.0, abs=1e-14)     # rest: det F = 1
    A = np.array([[0.03, -0.2], [0.1, -0.05]])                  # uhat = A y: det F = det(I + A)
    _set_uhat(solver, lambda y: y @ A.T)
    assert solver.min_det_F()[0] == pytest.approx(np.linalg.det(np.eye(2) + A), rel=1e-12)
    # fold one element: reflect one vertex of cell 0 across the opposite edge
    tri = solver.cm.mesh.cells()[0]
    y = solver.cm.mesh.coordinates()
    a, b, c = y[tri]
    e = (c - b) / np.linalg.norm(c - b)
    refl = b + 2 * np.dot(a - b, e) * e - (a - b)
    _set_uhat(solver, lambda yy: np.where(np.all(yy == a, axis=1)[:, None], refl - a, 0.0))
    with pytest.raises(SolverError, match=r"inverted element: det F = -"):
        solver.check_state(3, 0.5, [1.0])
    solver.uhat.vector().zero()
    x = solver.vp.vector().get_local()
    x[5] = np.nan
    solver.vp.vector().set_local(x)
    with pytest.raises(SolverError, match=r"velocity/pressure holds 1 NaN/Inf.*step 3"):
        solver.check_state(3, 0.5, [1.0])


def _flaky_couple(monkeypatch, fail):
    """Make FSISolver._couple raise at the calls for which fail(n, calls_so_far_at_n) is true."""
    orig = FSISolver._couple
    calls = {}

    def couple(self, n, t):
        calls[n] = calls.get(n, 0) + 1
        if fail(n, calls[n]):
            raise SolverError("injected failure", n, t, [1.0, 2.0])
        return orig(self, n, t)

    monkeypatch.setattr(FSISolver, "_couple", couple)
    return calls


@pytest.mark.parametrize("extra", [{}, {"scheme": "bdf2", "newton": "reuse-lu", "lu_method": "superlu"}],
                         ids=["be-faithful", "bdf2-reuse-lu"])
def test_failed_step_is_recovered_with_substeps(monkeypatch, tmp_path, extra):
    num = preset("tiny", cycles=1, **extra)
    ref = alefsi.simulate(CASE, num, quiet=True, compare=False)
    finer = alefsi.simulate(CASE, num.with_(steps_per_cycle=2 * num.steps_per_cycle), quiet=True,
                            compare=False)
    _flaky_couple(monkeypatch, lambda n, k: n == 7 and k == 1)       # the full step 7 fails once
    res = alefsi.simulate(CASE, num, out=tmp_path / "run", quiet=True, compare=False)
    rec = res.summary["recoveries"]
    assert [(r["step"], r["substeps"]) for r in rec] == [(7, 2)]
    assert "injected failure" in rec[0]["reason"]
    assert np.array_equal(res.P[:6], ref.P[:6])                  # state before the step restored exactly
    series = np.load(tmp_path / "run" / "series.npz")
    assert series["substeps"][6] == 2 and np.all(np.delete(series["substeps"], 6) == 1)
    # the recovered run differs only by the local error of one sub-stepped step: far below the
    # time-discretisation error of the run itself (measured by halving dt)
    d_recovery = np.max(np.abs(res.P - ref.P))
    d_time = np.max(np.abs(finer.P[1::2] - ref.P))
    assert 0 < d_recovery < 0.2 * d_time
    assert "recovered with 2 backward-Euler sub-steps" in (tmp_path / "run" / "run.log").read_text()


def test_unrecoverable_step_fails_with_history_and_leaves_last_good_state(monkeypatch, tmp_path):
    num = preset("tiny", cycles=1, max_retries=2)
    calls = _flaky_couple(monkeypatch, lambda n, k: n == 5)
    run = tmp_path / "run"
    with pytest.raises(SolverError) as ei:
        alefsi.simulate(CASE, num, out=run, quiet=True, compare=False)
    msg = str(ei.value)
    assert calls[5] == 3                                          # full step + 2 and 4 sub-steps
    assert "2 time-step halvings failed too (last, 4 sub-steps" in msg
    assert f"(step 5, t = {5 * num.dt}" in msg and "[1.000e+00, 2.000e+00]" in msg
    assert str(run / "checkpoint.npz") in msg
    assert not (run / "summary.json").exists()
    case, num2, _ = read_run_input(run)
    assert num2 == num
    solver = FSISolver(case, num2)
    from alefsi.output.rundir import run_key
    step, state, arrays, info = load_checkpoint(run, run_key(case, num2), solver.levels.sizes())
    assert step == 4 and arrays["P"].shape == (4, num.n_stations) and info["failed_step"] == 5
    assert np.load(run / "series.npz")["failed_step"] == 5
    # the saved state is usable: a resume with more retries (here: no injected failure) completes
    monkeypatch.undo()
    res = alefsi.simulate(case, num2.with_(max_retries=3), out=run, quiet=True, compare=False,
                          resume=True)
    assert res.summary["resumed_from_step"] == 4 and res.summary["steps"] == num.n_steps


def test_nan_inside_a_step_is_caught_by_the_step_and_recovered(monkeypatch):
    orig = FSISolver._couple
    hit = []

    def couple(self, n, t):
        info = orig(self, n, t)
        if n == 3 and not hit:                  # the converged state of step 3 goes bad once
            hit.append(1)
            x = self.vp.vector().get_local()
            x[0] = np.inf
            self.vp.vector().set_local(x)
            self.vp.vector().apply("insert")
        return info

    monkeypatch.setattr(FSISolver, "_couple", couple)
    res = alefsi.simulate(CASE, preset("tiny", cycles=1), quiet=True, compare=False)
    rec = res.summary["recoveries"]
    assert [r["step"] for r in rec] == [3] and "NaN/Inf" in rec[0]["reason"]
    assert np.all(np.isfinite(res.P))


def test_resume_refuses_other_inputs(tmp_path):
    run = tmp_path / "run"
    alefsi.simulate(CASE, preset("tiny", cycles=1, checkpoint_every=4), out=run, quiet=True,
                    compare=False)
    assert not (run / "checkpoint.npz").exists()                  # removed once summary.json exists
    with pytest.raises(CheckpointError, match="nothing to resume"):
        alefsi.simulate(CASE, preset("tiny", cycles=1, checkpoint_every=4), out=run, quiet=True,
                        resume=True)
    # a checkpoint of other inputs, and a damaged one, are refused
    from alefsi.output.rundir import run_key
    from alefsi.timedomain.checkpoint import STATE_FIELDS, save_checkpoint
    num = preset("tiny", cycles=1, checkpoint_every=4)
    sizes = FSISolver(CASE, num).levels.sizes()
    state = {f: np.zeros(sizes[f]) for f in STATE_FIELDS}
    save_checkpoint(run, "another-key", 4, state, {}, {})
    with pytest.raises(CheckpointError, match="belongs to other inputs"):
        load_checkpoint(run, run_key(CASE, num), sizes)
    (run / "checkpoint.npz").write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(CheckpointError, match="damaged"):
        load_checkpoint(run, run_key(CASE, num), sizes)
    d = json.loads((run / "run.json").read_text())
    d["numerics"]["nz"] = 64
    (run / "run.json").write_text(json.dumps(d))
    with pytest.raises(CheckpointError, match="key does not match"):
        read_run_input(run)


def _cli(*args, **kw):
    return subprocess.run([ALEFSI, *args], capture_output=True, text=True, **kw)


def test_cli_resume_usage_errors(tmp_path):
    r = _cli("simulate", "--resume", str(tmp_path), "--Wo", "2")
    assert r.returncode == 2 and "drop --Wo" in r.stderr + r.stdout
    r = _cli("simulate", "--resume", str(tmp_path))
    assert r.returncode == 2 and "run.json" in r.stderr + r.stdout
    r = _cli("simulate", "--gamma", "1", "--out", str(tmp_path / "x"))
    assert r.returncode == 2 and "--Wo" in r.stderr + r.stdout


@pytest.mark.parametrize("extra", [[], ["--scheme", "bdf2", "--newton", "reuse-lu", "--lu-method",
                                        "superlu", "--inner-rtol", "0.01"],
                                   ["--scheme", "bdf2", "--newton", "reuse-lu", "--lu-method", "mumps"]],
                         ids=["be-faithful", "bdf2-superlu", "bdf2-mumps"])
def test_sigkill_mid_cycle_then_resume_gives_identical_outputs(tmp_path, extra):
    args = ["simulate", "--Wo", "2", "--gamma", "1", "--preset", "tiny", "--cycles", "8",
            "--checkpoint-every", "20", "--no-compare", "--quiet", *extra]
    full, killed = tmp_path / "full", tmp_path / "killed"
    assert _cli(*args, "--out", str(full)).returncode == 0
    p = subprocess.Popen([ALEFSI, *args, "--out", str(killed)], stdout=subprocess.DEVNULL)
    log = killed / "run.log"
    deadline = time.time() + 120
    while time.time() < deadline:
        if log.exists() and "checkpoint step 60" in log.read_text():
            os.kill(p.pid, signal.SIGKILL)                       # steps 61.. of cycle 3 (49..72) lost
            break
        if p.poll() is not None:
            pytest.fail("run ended before it could be killed")
        time.sleep(0.005)
    p.wait()
    assert p.returncode == -signal.SIGKILL
    assert not (killed / "summary.json").exists()
    r = _cli("simulate", "--resume", str(killed), "--max-retries", "5", "--no-compare", "--quiet")
    assert r.returncode == 0, r.stdout + r.stderr
    a, b = np.load(full / "series.npz"), np.load(killed / "series.npz")
    for k in ("P", "UY", "UZ", "Q_in", "Q_out", "coupling_its", "newton_fs", "newton_mesh"):
        assert np.array_equal(a[k], b[k]), k
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (full, killed))
    assert sb["resumed_from_step"] in (60, 80, 100) and sa["resumed_from_step"] is None
    for k in ("P1_sim", "P0_sim_re", "P0_sim_im", "UY1_sim", "UZ1_sim"):
        assert sa[k] == sb[k], k
    assert sa["factorizations"] == sb["factorizations"]
    assert _cli("simulate", "--resume", str(killed)).stdout.startswith("alefsi:")   # complete: no-op


def test_run_that_misses_stop_tol_says_so():
    res = alefsi.simulate(CASE, preset("tiny", stop_tol=1e-12), quiet=True, compare=False)
    assert not res.summary["stopped_early"]
    msg = [w for w in res.summary["warnings"] if w.startswith("not periodic yet")]
    assert len(msg) == 1 and f"{res.summary['cycle_change_P'][-1]:.3e}" in msg[0]
    ok = alefsi.simulate(CASE, preset("tiny"), quiet=True, compare=False)      # no stop_tol: no claim
    assert not any(w.startswith("not periodic yet") for w in ok.summary["warnings"])
