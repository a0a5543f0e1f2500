"""The O(beta) perturbation FEM (issue 12), layered: exact limits -> the time-domain FEM on the same
mesh and forms (its difference must vanish under time refinement at the scheme's order) -> mesh
convergence -> the command line.  Tiny meshes; expected values from closed forms or from the
independent time-domain solver, never from the perturbation solver itself.
"""
import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

dolfin = pytest.importorskip("dolfin")

import alefsi  # noqa: E402
import theory  # noqa: E402
from alefsi.case import Case, Numerics, preset  # noqa: E402
from alefsi.perturbation.run import simulate_perturbation  # noqa: E402

pytestmark = pytest.mark.dolfin
ALEFSI = str(Path(sys.executable).parent / "alefsi")
TINY = dict(nz=32, ny_fluid=4, ny_solid=3, n_stations=33)


def rms(a):
    return float(np.sqrt(np.mean(np.abs(np.asarray(a)) ** 2)))


def test_rigid_wall_limit_is_womersley_flow_without_time_error():
    """gamma -> 0, beta -> 0: the first-order flow rate is f0(Wo) (-dP/dZ = 1) with no time-step
    error, converging under refinement of the fluid rows (measured |Q/f0 - 1| = 0.0076 with 8 rows,
    0.0040 with 16); the pressure is linear and in phase; the mean has no transient (in = out)."""
    Wo = 2.0
    case = Case.from_dimensionless(Wo, 1e-4, beta=1e-6, eps_f=0.1)
    x = 1j ** 1.5 * Wo / 2
    f0 = 1.0 / (1j * Wo ** 2) * (1.0 - np.tan(x) / x)         # Womersley flow rate per -dP/dZ
    err = []
    for ny in (8, 16):
        num = Numerics(mesh="structured", nz=40, ny_fluid=ny, ny_solid=2, n_stations=21)
        res = simulate_perturbation(case, num, quiet=True, compare=False)
        Qa = [res.summary[k][0] + 1j * res.summary[k][1] for k in ("Q_in_harmonic", "Q_out_harmonic")]
        err.append(max(abs(q / f0 - 1) for q in Qa))
        assert np.abs(res.P0_sim[2:-2] - (1 - res.Z[2:-2])).max() < 0.01
        q1 = res.summary["Q1_in_sim"]
        assert abs(q1 - res.summary["Q1_out_sim"]) < 1e-6 * abs(q1)
    assert err[0] < 0.01 and err[1] < 0.6 * err[0], err


def test_quasi_static_limit_gives_the_theory_shape_of_the_streaming_pressure():
    """Wo, gamma -> 0 with Wo^2/gamma small: <Q1> -> 1/16 and <P1> -> 12 Z (1 - Z) <Q1> (the theory's
    limit, written out here); measured at (Wo, gamma) = (0.1, 0.002): <Q1> 0.0621 (0.6 % below),
    <P1> within 0.007 of 12 Z (1 - Z) <Q1> in the interior.  (With Wo^2/gamma large the FEM's flux
    leaves 1/16 at any eps: docs/perturbation.md.)"""
    case = Case.from_dimensionless(0.1, 0.002, beta=1e-3, eps_f=0.05)
    res = simulate_perturbation(case, Numerics(mesh="structured", nz=80, ny_fluid=8, ny_solid=4,
                                               n_stations=41), quiet=True, compare=False)
    Z, Q1 = res.Z, res.summary["Q1_in_sim"]
    assert Q1 == pytest.approx(1 / 16, rel=0.02)
    inner = (Z >= 0.2) & (Z <= 0.8)
    assert np.abs(res.P1_sim[inner] - 12 * Z[inner] * (1 - Z[inner]) * Q1).max() < 0.01


def test_time_domain_converges_to_the_perturbation_fem():
    """Same mesh, forms and tau_M: the time-domain (BDF2, periodic) <P>/beta and first harmonic
    approach the perturbation FEM as dt -> 0 at about second order (measured orders ~2 for P0 and
    ~1.9 for <P>/beta at 24 -> 48 -> 96 steps/cycle); the remainder is the time-domain run's O(beta)
    content."""
    case = Case.paper(2.0, 1.0)
    d0, d1 = [], []
    for spc in (24, 48, 96):
        num = preset("fast", **TINY, steps_per_cycle=spc, cycles=8, stop_tol=1e-9,
                     coupling_rtol=1e-8, inner_rtol=1e-3, grade_z=0.0)
        td = alefsi.simulate(case, num, quiet=True, compare=False)
        pt = simulate_perturbation(case, num, quiet=True, compare=False)
        d0.append(rms(td.P0_sim - pt.P0_sim))
        d1.append(rms(td.P1_sim - pt.P1_sim))
    order0 = math.log2(d0[0] / d0[1]), math.log2(d0[1] / d0[2])
    order1 = math.log2(d1[0] / d1[1])
    assert min(order0) > 1.5, (d0, order0)
    assert order1 > 1.3, (d1, order1)
    assert d1[-1] < 0.1 * rms(pt.P1_sim)            # and it is small


def test_streaming_pressure_converges_under_mesh_refinement():
    """Nested meshes h, h/2, h/4: successive differences of <P>/beta shrink at order >= 1."""
    case = Case.paper(2.0, 1.0)
    P1 = [simulate_perturbation(case, preset("fast", nz=16 * k, ny_fluid=2 * k, ny_solid=2 * k,
                                             n_stations=33, grade_z=0.0), quiet=True,
                                compare=False).P1_sim for k in (1, 2, 4)]
    d1, d2 = rms(P1[0] - P1[1]), rms(P1[1] - P1[2])
    assert math.log2(d1 / d2) >= 1.0, (d1, d2)


def test_cli_perturbation_run_and_sweep(tmp_path):
    argv = [ALEFSI, "simulate", "--method", "perturbation", "--Wo", "2", "--gamma", "1", "--preset",
            "tiny", "--out", str(tmp_path / "run")]
    r = subprocess.run(argv + ["--cycles", "9"], capture_output=True, text=True)
    assert r.returncode == 2 and "--cycles is ignored by --method perturbation" in r.stderr
    assert not (tmp_path / "run").exists()                    # a refused run leaves no folder
    r = subprocess.run(argv, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert s["method"] == "perturbation" and len(s["P1_sim"]) == len(s["Z"]) and "rmse_P1" in s["rmse"]
    from alefsi.data import archive
    red = archive.reduce_run_dir(tmp_path / "run")           # archives and figures read it as a run
    assert np.allclose(red.P1, s["P1_sim"])
    r = subprocess.run([ALEFSI, "sweep", "--Wo", "1,2", "--gamma", "1", "--preset", "tiny",
                        "--out", str(tmp_path / "sw")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader(open(tmp_path / "sw" / "sweep.csv")))
    assert [float(x["Wo"]) for x in rows] == [1.0, 2.0]
    assert {"rmse_P0", "rmse_P1", "Q1_sim", "Q1_theory", "wall_s", "cells"} <= set(rows[0])
    th = theory.streaming(2.0, 1.0, *theory.params.paper_foundation(1.0)).Q1
    assert float(rows[1]["Q1_theory"]) == pytest.approx(float(th), rel=1e-3)
    assert (tmp_path / "sw" / "sweep_map.png").stat().st_size > 0
    with np.load(tmp_path / "sw" / "sweep_profiles.npz") as z:   # the profiles, in the CSV's order
        assert list(z["Wo"]) == [1.0, 2.0] and np.allclose(z["Z"], s["Z"])
        # the sweep's Wo = 2 row (solver reused after Wo = 1) is the run above; that run took the paper's
        # dimensional values (Wo = 2.0000016, gamma = 0.9999919), hence 1e-4 (the rows differ by ~0.1)
        assert np.allclose(z["P1"][1], s["P1_sim"], rtol=0, atol=1e-4)
        assert not np.allclose(z["P1"][0], s["P1_sim"], rtol=0, atol=1e-2)
        assert float(rows[1]["max_P1_sim"]) == pytest.approx(z["P1"][1].max(), rel=1e-8)
    r = subprocess.run([ALEFSI, "simulate", "--method", "perturbation", "--Wo", "2", "--gamma", "1",
                        "--write-published-layout", "--out", str(tmp_path / "x")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "write-published-layout" in r.stderr


def test_the_outlet_backflow_term_shifts_the_mean_outlet_pressure():
    """At large Wo^2/gamma (here 45) the outlet backflow stabilisation, active while the outflow
    reverses, imposes a mean outlet pressure of order rho <v^2> (in units of beta p0 ~ Wo^2/gamma)
    that the theory's <P1>(1) = 0 does not have: measured <P>/beta(Z=1) = -0.111 with it, -0.001
    without; <Q1> 0.0710 with it and 0.0610 without (the theory's limit 1/16 = 0.0625)."""
    case = Case.from_dimensionless(0.3, 0.002, beta=1e-3, eps_f=0.05)
    num = Numerics(mesh="structured", nz=80, ny_fluid=8, ny_solid=4, n_stations=41)
    on = simulate_perturbation(case, num, quiet=True, compare=False)
    off = simulate_perturbation(case, num.with_(backflow=False), quiet=True, compare=False)
    assert on.P1_sim[-1] < -0.05 and abs(off.P1_sim[-1]) < 0.01
    assert abs(off.summary["Q1_in_sim"] - 1 / 16) < 0.05 / 16
    assert on.summary["Q1_in_sim"] > 1.08 / 16


def test_the_traction_end_layer_offsets_the_mean_pressure():
    """Issue 21: the paper's traction end condition (symmetric viscous stress, zero shear traction on
    inlet and outlet) is not satisfied by developed flow; its end layer changes the momentum flux
    rho int v_z^2 dy, which offsets the mean pressure of the whole channel by ~ -0.0153 N,
    N = (Wo^2/gamma)|Q0a|^2 (here 6.9: the estimate -0.105), leaving <Q1> alone.  Measured here
    (nz = 80, 16 fluid rows, no backflow term): interior offset -0.103, rmse 0.106 with the traction
    condition; rmse 0.0093 with --end-bc do-nothing (-p n + mu grad v n), whose natural condition
    developed flow satisfies."""
    from alefsi.config.validate import END_LAYER_K, dynamic_pressure_numbers
    case = Case.from_dimensionless(1.0, 1e-3, beta=1e-3, eps_f=0.05, eps_s=0.05)
    num = Numerics(mesh="structured", nz=80, ny_fluid=16, ny_solid=4, n_stations=41, backflow=False)
    assert -END_LAYER_K * max(dynamic_pressure_numbers(case.groups)) == pytest.approx(-0.105, abs=0.002)
    out = {}
    for end in ("traction", "do-nothing"):
        r = simulate_perturbation(case, num.with_(end_bc=end), quiet=True)
        D = r.P1_sim - np.asarray(r.summary["rmse"]["theory"]["P1"])
        out[end] = (float(np.mean(D[10:31])), r.summary["rmse"]["rmse_P1"], r.summary["Q1_in_sim"],
                    r.summary["validity"])
    tr, dn = out["traction"], out["do-nothing"]
    assert -0.13 < tr[0] < -0.08 and tr[1] > 0.08
    assert tr[3]["verdict"] == "outside" and "end_layer" in tr[3]["codes"]
    assert abs(dn[0]) < 0.015 and dn[1] < 0.015 and "end_layer" not in dn[3]["codes"]
    assert tr[2] == pytest.approx(dn[2], rel=0.01)                 # the mean flux is not the effect


def test_flow_rate_control_against_appendix_b():
    """Flow control (Appendix B): the inlet pressure is the unknown that gives the inlet flow rate
    q0 cos T and a zero mean flux; the FEM follows the theory's flow-control P0a (eq:
    Pa0_soln_q_control) and <P1> (eq:P1_avg_q_control): measured RMSE 2.3 % and 1.2 % of their
    maxima on this mesh (the time domain's flow control: tests/test_flow_control.py)."""
    case = Case.from_dimensionless(2.0, 1.0, control="flow")
    res = simulate_perturbation(case, preset("fast", nz=64, ny_fluid=6, ny_solid=4, n_stations=65),
                                quiet=True)
    s = res.summary
    assert s["control"] == "flow"
    assert s["Q_in_harmonic"][0] == pytest.approx(1.0, abs=1e-7) and abs(s["Q_in_harmonic"][1]) < 1e-7
    assert abs(s["Q1_in_sim"]) < 1e-5 and abs(s["Q1_out_sim"]) < 1e-5
    d = case.groups
    pr = theory.primary(d.Wo, d.gamma, d.theta, d.vartheta, control="flow", Z=res.Z)
    st = theory.streaming(d.Wo, d.gamma, d.theta, d.vartheta, control="flow", Z=res.Z)
    assert rms(res.P0_sim - pr.P0a) < 0.05 * np.abs(pr.P0a).max()
    assert rms(res.P1_sim - st.P1) < 0.03 * np.abs(st.P1).max()


def test_a_sweep_on_one_mesh_does_not_grow_in_memory():
    """Cases that reuse one mesh must not keep their matrices or factors: an earlier version grew by
    ~125 MB per case on the fast mesh (~25 MB on this tiny one; a matrix read by petsc4py's
    getValuesCSR is never freed) and `reproduce --all` was killed at 24 GB.  The resident size after
    the 2nd case and after the 8th may differ by allocator noise only."""
    import ctypes
    import gc

    from alefsi.pipeline.sweep import sweep
    libc = ctypes.CDLL("libc.so.6")

    def rss_mb():
        gc.collect()
        libc.malloc_trim(0)                      # the freed memory back to the system first
        with open("/proc/self/status") as fh:
            return next(int(x.split()[1]) for x in fh if x.startswith("VmRSS")) / 1024

    seen = []
    num = preset("fast", nz=128, ny_fluid=8, ny_solid=6)
    sweep([0.5 + 0.25 * k for k in range(8)], [1.0], numerics=num,
          log=lambda msg: seen.append(rss_mb()))
    assert seen[-1] - seen[1] < 20.0, [round(x) for x in seen]


def test_a_sweep_on_two_processes_is_the_serial_sweep():
    """--jobs 2 shares the gamma values (meshes) between two spawned processes: the rows, their
    order and the profiles are the serial sweep's (the same operations per mesh; to round-off, not
    bit for bit: a CI run differed in the 15th digit, the theory's numbers as much as the FEM's)."""
    from alefsi.pipeline.sweep import NUMERIC_COLUMNS, sweep
    num = preset("tiny")
    lines = []
    serial = sweep([1.0, 2.0], [0.5, 1.5], numerics=num, log=lambda m: None)
    two = sweep([1.0, 2.0], [0.5, 1.5], numerics=num, log=lines.append, jobs=2)
    assert [(r["gamma"], r["Wo"]) for r in two] == [pytest.approx(x, rel=1e-12) for x in
                                                    [(0.5, 1.0), (0.5, 2.0), (1.5, 1.0), (1.5, 2.0)]]
    for a, b in zip(serial, two):
        assert {k: pytest.approx(a[k], rel=1e-12, nan_ok=True) for k in NUMERIC_COLUMNS if k != "wall_s"} == \
            {k: b[k] for k in NUMERIC_COLUMNS if k != "wall_s"}
        assert (a["validity"], a["validity_reasons"]) == (b["validity"], b["validity_reasons"])
        assert np.allclose(a["P1_profile"], b["P1_profile"], rtol=0,
                           atol=1e-12 * np.abs(a["P1_profile"]).max())
    assert len(lines) == 4 and lines[-1].startswith("[sweep] 4/4 (100%)")
    assert serial[0]["rmse_P1"] != serial[2]["rmse_P1"]          # the two gamma values differ
