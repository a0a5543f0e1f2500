"""A single case under `mpirun -n 2` gives the serial answer (issue 4), on a tiny mesh.

Both the faithful path (BE, dolfin Newton) and the fast path (BDF2, kept MUMPS factors, theory
start) are compared with a serial run of the same numerics.  The partitioned problem has the same
equations; only the order of floating-point operations in assembly and LU differs, so the reduced
outputs agree to round-off amplified by the solves (measured ~1e-12); the tolerance 1e-8 of the
quantities' size (~1) is far below any discretisation effect (>= 1e-4 between meshes).
"""
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

dolfin = pytest.importorskip("dolfin")

import alefsi  # noqa: E402
from alefsi.case import Case, preset  # noqa: E402

pytestmark = [pytest.mark.dolfin,
              pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not installed")]
ALEFSI = str(Path(sys.executable).parent / "alefsi")
FAST = {"scheme": "bdf2", "newton": "reuse-lu", "lu_method": "mumps", "inner_rtol": 0.01,
        "init": "theory"}


def _mpirun_simulate(*args):
    """`mpirun -n 2 alefsi simulate ARGS` in a clean MPI environment."""
    cmd = ["mpirun", "-n", "2", "--oversubscribe", ALEFSI, "simulate", *args]
    if os.geteuid() == 0:
        cmd.insert(1, "--allow-run-as-root")
    # this process has initialised MPI (dolfin) as a singleton: its Open MPI/PMIx variables would
    # make mpirun's children join it
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_", "PMI_"))}
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env)


@pytest.mark.parametrize("extra", [{}, FAST], ids=["be-faithful", "bdf2-reuse-lu-theory-start"])
def test_two_ranks_equal_serial(tmp_path, extra):
    num = preset("tiny", **extra)
    ser = alefsi.simulate(Case.paper(2.0, 1.0), num, quiet=True, compare=False)
    flags = [a for k, v in extra.items() for a in (f"--{k.replace('_', '-')}", str(v))]
    out = tmp_path / "mpi"
    r = _mpirun_simulate("--Wo", "2", "--gamma", "1", "--preset", "tiny", *flags, "--out", str(out),
                         "--no-compare", "--quiet")
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    s = json.loads((out / "summary.json").read_text())
    assert s["mesh"]["mpi_ranks"] == 2 and s["mesh"]["cells"] == ser.summary["mesh"]["cells"]
    series = np.load(out / "series.npz")
    for k in ("P", "UY", "UZ", "Q_in", "Q_out"):
        np.testing.assert_allclose(series[k], getattr(ser, k), rtol=0, atol=1e-8, err_msg=k)
    for k in ("P1_sim", "UY1_sim", "UZ1_sim"):
        np.testing.assert_allclose(s[k], ser.summary[k], rtol=0, atol=1e-8, err_msg=k)
    assert s["iterations"] == ser.summary["iterations"]
    snap = np.load(out / "snapshot_T0.npz")                  # gathered from both ranks
    assert len(snap["triangles"]) == s["mesh"]["cells"]


def test_failure_on_one_rank_aborts_the_job_instead_of_hanging(tmp_path):
    """run.log is a folder: only rank 0 (the writer) fails, after the up-front checks that every
    rank makes; the job must end, not wait forever."""
    run = tmp_path / "run"
    (run / "run.log").mkdir(parents=True)
    r = _mpirun_simulate("--Wo", "2", "--gamma", "1", "--preset", "tiny", "--out", str(run),
                         "--quiet")
    assert r.returncode != 0
    assert "run.log: Is a directory" in r.stderr
