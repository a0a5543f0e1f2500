"""A run given in physical units, the SI outputs, provenance, protection of finished runs, failures in
run.log and readable progress (issue 13, items 1-5), on the `tiny` preset.

Expected SI factors are written out here from the paper's values (p0 = 7584.3 Pa, h0 = b0 = 45 um,
E = 0.59 MPa, nu = 0.45, mu_f = 0.12 Pa s, l = 1.4504 mm), not taken from the code under test."""
import json
import re

import numpy as np
import pytest

dolfin = pytest.importorskip("dolfin")

from alefsi.cli import main  # noqa: E402
from theory.params import paper_physical  # noqa: E402

pytestmark = pytest.mark.dolfin
REDUCED = ("Z", "P1_sim", "P0_sim_re", "P0_sim_im", "UY1_sim", "UZ1_sim", "UY_T0_sim", "UZ_T0_sim",
           "Q_in_harmonic", "Q1_in_sim", "Q1_out_sim")


def _dims(pc):
    return ["--h0", repr(pc.h0), "--b0", repr(pc.b0), "--l", repr(pc.l), "--E", repr(pc.E), "--nu",
            repr(pc.nu), "--rho-f", repr(pc.rho_f), "--mu-f", repr(pc.mu_f), "--omega",
            repr(pc.omega), "--p0", repr(pc.p0)]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The paper's case (Wo = 2, gamma = 1) given by its groups and by its dimensional values."""
    root = tmp_path_factory.mktemp("runs")
    common = ["--preset", "tiny", "--quiet", "--progress-every", "5"]
    assert main(["simulate", "--Wo", "2", "--gamma", "1", *common, "--out", str(root / "groups")]) == 0
    assert main(["simulate", *_dims(paper_physical(2.0, 1.0)), *common,
                 "--out", str(root / "si")]) == 0
    load = lambda name: json.loads((root / name / "summary.json").read_text())   # noqa: E731
    return root, load("groups"), load("si")


def test_the_dimensional_run_equals_the_run_given_its_groups(runs):
    _, a, b = runs
    assert a["case"]["scaled"] == b["case"]["scaled"]
    for k in REDUCED:
        np.testing.assert_allclose(np.asarray(b[k]), np.asarray(a[k]), rtol=0, atol=1e-12, err_msg=k)


def test_summary_si_block_in_pascal_metre_and_microlitres(runs):
    _, s, _ = runs
    si = s["si"]
    p0, h0, b0, E, nu, mu, l = 7584.3, 45e-6, 45e-6, 0.59e6, 0.45, 0.12, 1.4504e-3
    G = E / (2 * (1 + nu))
    C_W = (1 - 2 * nu) / (2 * (1 - nu)) * b0 / G
    beta, u_c, q_c = C_W * p0 / h0, C_W * p0, p0 * h0 ** 3 / (mu * l)
    np.testing.assert_allclose(si["Z_m"], np.asarray(s["Z"]) * l, rtol=1e-12)
    np.testing.assert_allclose(si["P_harmonic_Pa_re"], np.asarray(s["P0_sim_re"]) * p0, rtol=1e-12)
    np.testing.assert_allclose(si["P_mean_Pa"], np.asarray(s["P1_sim"]) * beta * p0, rtol=1e-9)
    np.testing.assert_allclose(si["UY_T0_m"], np.asarray(s["UY_T0_sim"]) * u_c, rtol=1e-9)
    np.testing.assert_allclose(si["UZ_mean_m"], np.asarray(s["UZ1_sim"]) * beta * u_c, rtol=1e-9)
    assert si["Q_in_mean_m2_s"] == pytest.approx(s["Q1_in_sim"] * beta * q_c, rel=1e-9)
    # m^2/s per unit width x 1 mm of width = m^3/s; x 1e9 uL/m^3 x 60 s/min
    assert si["Q_in_mean_uL_min_per_mm"] == pytest.approx(si["Q_in_mean_m2_s"] * 1e-3 * 1e9 * 60)
    assert si["scales"]["period_s"] == pytest.approx(2 * np.pi / 17951.94)


def test_summary_and_run_json_record_provenance(runs):
    from petsc4py import PETSc
    root, s, _ = runs
    for p in (s["provenance"], json.loads((root / "groups" / "run.json").read_text())["provenance"]):
        assert p["versions"]["dolfin"] == dolfin.__version__
        assert p["versions"]["petsc"] == ".".join(map(str, PETSc.Sys.getVersion()))
        assert p["host"]["cpu_count"] >= 1


def test_progress_lines_carry_percentage_elapsed_and_eta(runs):
    root, s, _ = runs
    log = (root / "groups" / "run.log").read_text()
    n = s["steps"]                                                # tiny: 2 cycles of 24 steps
    assert f"  step 5/{n} " in log and f"{100 * 5 / n:.0f}% (5/{n} steps), elapsed 0:0" in log
    cycle1 = next(ln for ln in log.splitlines() if ln.startswith("  cycle 1/2"))
    assert re.search(rf"50% \(24/{n} steps\), elapsed \d+:\d\d, ETA \d+:\d\d$", cycle1)


def test_a_finished_run_is_not_overwritten_without_the_flag(runs, capsys):
    root, *_ = runs
    d = root / "groups"
    before = {f.name: f.read_bytes() for f in d.iterdir() if f.name != "run.log"}
    capsys.readouterr()
    assert main(["simulate", "--Wo", "2", "--gamma", "1", "--preset", "tiny", "--quiet",
                 "--out", str(d)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "holds a finished run" in err and "--overwrite" in err
    assert {f.name: f.read_bytes() for f in d.iterdir() if f.name != "run.log"} == before
    assert main(["simulate", "--Wo", "2", "--gamma", "1", "--preset", "tiny", "--cycles", "1",
                 "--quiet", "--overwrite", "--no-compare", "--out", str(d)]) == 0
    assert json.loads((d / "summary.json").read_text())["steps"] == 24


def test_a_device_with_a_thicker_layer(tmp_path):
    """b0 = 2 h0 (the old CLI forced b0 = h0): the groups follow and the mesh's solid is 2 h0 thick."""
    pc = paper_physical(2.0, 1.0)
    dims = _dims(pc)
    dims[dims.index("--b0") + 1] = repr(2 * pc.h0)
    assert main(["simulate", *dims, "--preset", "tiny", "--cycles", "1", "--quiet", "--no-compare",
                 "--out", str(tmp_path / "thick")]) == 0
    s = json.loads((tmp_path / "thick" / "summary.json").read_text())
    g = s["case"]["dimensionless"]
    assert g["eps_s"] == pytest.approx(2 * g["eps_f"]) and s["case"]["scaled"]["b0"] == pytest.approx(2.0)
    y = np.load(tmp_path / "thick" / "snapshot_T0.npz")["coordinates"][:, 1]
    assert y.max() == pytest.approx(3.0)                              # h0 + b0 in units of h0


def test_a_failure_in_setup_is_one_line_and_written_to_run_log(tmp_path, monkeypatch, capsys):
    from alefsi.timedomain.solver import FSISolver

    def boom(self):
        raise RuntimeError("boom in the probe")
    monkeypatch.setattr(FSISolver, "_roundoff_floor", boom)
    run = tmp_path / "run"
    code = main(["simulate", "--Wo", "2", "--gamma", "1", "--preset", "tiny", "--quiet", "--out",
                 str(run)])
    err = capsys.readouterr().err
    assert code == 1 and err.count("\n") == 1
    # a bug, never the user's mistake: said so, one line, the traceback in run.log only
    assert "internal error" in err and "RuntimeError: boom in the probe" in err and "run.log" in err
    assert "Traceback" not in err
    log = (run / "run.log").read_text()
    assert "[alefsi] FAILED: RuntimeError: boom in the probe" in log and "Traceback" in log


def test_a_large_beta_does_real_newton_work_instead_of_converging_at_once(tmp_path, capsys):
    """beta = 0.9 from rest: the full-load probe ends far above round-off; once that level was taken
    as the round-off floor and every step 'converged' with 0 Newton iterations (a silently wrong
    answer), then such a case was refused.  With the floor measured where Newton reaches round-off
    (tests/test_large_beta.py) and the load ramped over the first cycle, every step iterates to the
    real tolerance; the verdict says the theory does not apply."""
    import json
    code = main(["simulate", "--Wo", "2", "--gamma", "1", "--beta", "0.9", "--preset", "tiny",
                 "--cycles", "1", "--quiet", "--out", str(tmp_path / "b")])
    err = capsys.readouterr().err
    assert code == 0 and "warning: beta = 0.9 > 0.05" in err            # said before the run
    s = json.loads((tmp_path / "b" / "summary.json").read_text())
    with np.load(tmp_path / "b" / "series.npz") as z:
        assert z["newton_fs"].min() >= 1
    assert s["residual_roundoff_floor"] < 1e-10 * s["residual_scale"]
    assert s["validity"]["verdict"] == "outside" and s["min_det_F"] > 0


def test_a_failed_simulation_of_reproduce_is_exit_1_and_one_line(tmp_path, monkeypatch, capsys):
    from alefsi.timedomain.solver import FSISolver

    def boom(self):
        raise RuntimeError("boom in the probe")
    monkeypatch.setattr(FSISolver, "_roundoff_floor", boom)
    code = main(["reproduce", "--quick", "--preset", "tiny", "--out", str(tmp_path / "out")])
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("alefsi")]
    assert code == 1 and len(err) == 1
    assert "simulation Wo=2 gamma=1 failed: boom in the probe" in err[0] and "run.log" in err[0]
    assert not (tmp_path / "out" / "report.html").exists()



def test_harmonic_balance_that_gives_up_is_a_failed_run_not_a_bug(tmp_path, monkeypatch, capsys):
    """Newton-Krylov giving up (HarmonicBalanceError) is a failed run: 'simulation failed' with the
    reason, exit 1, never 'internal error'."""
    from alefsi.harmonic.balance import HarmonicBalance, HarmonicBalanceError

    def give_up(self, *a, **k):
        raise HarmonicBalanceError("GMRES stagnated at 1.8e-2 > eta", history=[27.0, 16.8])
    monkeypatch.setattr(HarmonicBalance, "solve", give_up)
    code = main(["simulate", "--Wo", "2", "--gamma", "1", "--preset", "tiny", "--quiet",
                 "--method", "harmonic-balance", "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err
    assert code == 1 and "simulation failed" in err and "internal error" not in err, err
    assert "GMRES stagnated" in err and err.count("\n") == 1
