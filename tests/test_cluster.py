"""Beyond one machine (issue 20): many independent cases on the ranks of an MPI job
(`--engine mpi`, mpi4py.futures: rank 0 schedules, the others compute, each case on its rank's
MPI.comm_self), and a reproduction driven by any scheduler (`--tasks`, `--task I`,
`--emit-jobs slurm`).  Oversubscribed on 2 cores: 3 ranks."""
import csv
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("dolfin")
pytestmark = [pytest.mark.dolfin,
              pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not installed")]
ROOT = Path(__file__).resolve().parents[1]
ENV = dict({k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_", "PMI_"))},
           PYTHONPATH=str(ROOT))


def _alefsi(*argv, ranks=None, timeout=900):
    cmd = [sys.executable, "-m", "alefsi.cli", *map(str, argv)]
    if ranks:
        cmd = ["mpirun", "-n", str(ranks), "--oversubscribe", *cmd]
        if os.geteuid() == 0:
            cmd.insert(1, "--allow-run-as-root")
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=ENV)


def _rows(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


def test_an_mpi_sweep_is_the_serial_sweep_and_a_failed_case_does_not_stop_it(tmp_path):
    """gamma = 1e-5 is not a slender channel at the paper's geometry (eps_f = 9.8): its cases fail
    (a row that says why), the others finish, on the MPI engine as in the serial sweep."""
    grid = ["--Wo", "1,2", "--gamma", "1e-5,0.5,1", "--preset", "tiny", "--quiet"]
    mpi = _alefsi("sweep", *grid, "--engine", "mpi", "--out", tmp_path / "mpi", ranks=3)
    ser = _alefsi("sweep", *grid, "--out", tmp_path / "serial")
    for r in (mpi, ser):
        assert r.returncode == 1, r.stderr[-3000:]                   # 2 failed cases: exit 1
        assert r.stderr.count("failed:") == 2 and "gamma=1e-05" in r.stderr
    a, b = _rows(tmp_path / "mpi" / "sweep.csv"), _rows(tmp_path / "serial" / "sweep.csv")
    assert len(a) == len(b) == 6
    for x, y in zip(a, b):
        assert {k: x[k] for k in x if k != "wall_s"} == {k: y[k] for k in y if k != "wall_s"}
    assert [x["validity"] for x in a] == ["failed", "failed"] + [x["validity"] for x in a[2:]]
    assert "ParameterError" in a[0]["validity_reasons"] and "eps_f" in a[0]["validity_reasons"]
    with np.load(tmp_path / "mpi" / "sweep_profiles.npz") as z:
        assert z["P1"].shape[0] == 6 and np.isnan(z["P1"][0]).all() and np.isfinite(z["P1"][2:]).all()


def test_tasks_then_the_plain_command_computes_nothing(tmp_path):
    out = tmp_path / "out"
    r = _alefsi("reproduce", "--quick", "--preset", "tiny", "--out", out, "--tasks")
    assert r.returncode == 0 and r.stdout.strip().splitlines()[-1] == "1"
    r = _alefsi("reproduce", "--quick", "--preset", "tiny", "--out", out, "--task", "1")
    assert r.returncode == 2 and "0..0" in r.stderr
    r = _alefsi("reproduce", "--quick", "--preset", "tiny", "--out", out, "--task", "0")
    assert r.returncode == 0, r.stderr[-2000:]
    assert "0: simulation Wo=2 gamma=1 (cached)" in _alefsi("reproduce", "--quick", "--preset", "tiny",
                                                            "--out", out, "--tasks").stdout
    r = _alefsi("reproduce", "--quick", "--preset", "tiny", "--out", out)
    assert r.returncode == 0 and "0 simulations computed, 1 reused" in r.stdout, r.stdout[-2000:]


def test_two_tasks_at_once_on_one_cache(tmp_path):
    """Two different tasks started together write their own cache entries; the same task twice at
    once: the second is refused with the first's pid (its folder is locked), nothing is corrupted."""
    out = tmp_path / "out"
    base = [sys.executable, "-m", "alefsi.cli", "reproduce", "--all", "--preset", "tiny", "--out",
            str(out), "--task"]
    procs = [subprocess.Popen(base + [i], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              env=ENV) for i in ("0", "1", "1")]
    res = [p.communicate(timeout=900) + (p.returncode,) for p in procs]
    assert res[0][2] == 0, res[0][1][-2000:]
    codes = sorted(r[2] for r in res[1:])
    assert codes in ([0, 0], [0, 2]), [r[1][-500:] for r in res]   # the twin: refused or after
    if codes == [0, 2]:
        assert any("being written by process" in r[1] for r in res[1:])
    listing = _alefsi("reproduce", "--all", "--preset", "tiny", "--out", out, "--tasks").stdout
    assert re.search(r"^0: .*\(cached\)$", listing, re.M) and re.search(r"^1: .*\(cached\)$", listing, re.M)
    assert not list(out.rglob(".alefsi.lock"))


def test_the_emitted_slurm_scripts_are_valid_shell_with_the_plan_s_array(tmp_path):
    out = tmp_path / "out"
    n = int(_alefsi("reproduce", "--all", "--preset", "tiny", "--out", out, "--tasks")
            .stdout.strip().splitlines()[-1])
    r = _alefsi("reproduce", "--all", "--preset", "tiny", "--out", out, "--emit-jobs", "slurm",
                "--ranks-per-task", "2", "--container", "/images/alefsi.sif")
    assert r.returncode == 0, r.stderr
    # the image is not on this machine: said (the jobs run where it is), not refused
    assert "--container /images/alefsi.sif is not a file on this machine" in r.stderr
    jobs = out / "jobs"
    for name in ("reproduce.sbatch", "figures.sbatch", "submit.sh"):
        assert subprocess.run(["bash", "-n", str(jobs / name)]).returncode == 0, name
    array = (jobs / "reproduce.sbatch").read_text()
    assert f"#SBATCH --array=0-{n - 1}" in array and '--task "$SLURM_ARRAY_TASK_ID"' in array
    # the container's own alefsi by its absolute path, srun's MPI plugin stated
    assert "srun --mpi=pmix -n 2 apptainer exec /images/alefsi.sif /opt/venv/bin/alefsi reproduce" in array
    assert str(out.resolve()) in array                               # absolute: jobs start elsewhere
    assert "--dependency=afterany:" in (jobs / "submit.sh").read_text()
    again = ["reproduce", "--all", "--preset", "tiny", "--out", out, "--emit-jobs", "slurm",
             "--ranks-per-task", "2", "--container", "/images/alefsi.sif"]
    assert _alefsi(*again).returncode == 0                           # the same scripts: rewritten
    (jobs / "figures.sbatch").write_text("# edited\n")
    r = _alefsi(*again)
    assert r.returncode == 2 and "figures.sbatch" in r.stderr and "--overwrite" in r.stderr
    assert (jobs / "figures.sbatch").read_text() == "# edited\n"    # an edited script stays
    assert _alefsi(*again, "--overwrite").returncode == 0            # unless asked
    assert "--cached-only" in (jobs / "figures.sbatch").read_text()
