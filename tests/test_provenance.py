"""Provenance (issue 13, item 3): `alefsi --version`, run.json and bundles record the package version,
the git commit, Python and the FEniCS versions and the host's cores.  The expected values are read
here independently (pyproject.toml, `git rev-parse`, importlib.metadata, os.cpu_count)."""
import json
import os
import platform
import re
import subprocess
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import pytest

from alefsi.case import Case, preset
from alefsi.output.rundir import read_run_input, write_run_input

ROOT = Path(__file__).resolve().parents[1]
ALEFSI = str(Path(sys.executable).parent / "alefsi")


def _pyproject_version():
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]


def _head():
    r = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True)
    return r.stdout.strip() if r.returncode == 0 else None


def test_version_flag_prints_version_commit_python_and_fenics():
    r = subprocess.run([ALEFSI, "--version"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stderr == ""
    line = r.stdout.strip()
    assert "\n" not in line
    assert line.startswith(f"alefsi {_pyproject_version()}")
    head = _head()
    if head:
        assert f"git {head[:12]}" in line
    assert f"Python {platform.python_version()}" in line
    dolfin_version = metadata.version("fenics-dolfin")
    assert f"dolfin {dolfin_version}" in line


def test_run_json_records_provenance_and_keeps_its_key(tmp_path):
    case, num = Case.paper(2.0, 1.0), preset("tiny")
    write_run_input(tmp_path, case, num)
    d = json.loads((tmp_path / "run.json").read_text())
    p = d["provenance"]
    assert p["alefsi"] == _pyproject_version()
    assert p["python"] == platform.python_version()
    assert p["host"]["cpu_count"] == os.cpu_count()
    assert p["host"]["usable_cores"] == len(os.sched_getaffinity(0))
    assert p["versions"]["dolfin"] == metadata.version("fenics-dolfin")
    assert p["versions"]["mshr"] == metadata.version("mshr")
    if _head():
        assert p["git"]["commit"] == _head() and isinstance(p["git"]["dirty"], bool)
    # provenance is not an input: the run still reads back, with the same key
    case2, num2, _ = read_run_input(tmp_path)
    assert num2 == num and case2.scaled == case.scaled


def test_git_commit_outside_a_checkout_is_none(tmp_path):
    from alefsi.output.provenance import git_commit
    assert git_commit(tmp_path) is None


@pytest.mark.parametrize("mod", ["dolfin", "petsc4py.PETSc", "mpi4py.MPI"])
def test_version_line_does_not_import_fenics(mod):
    """Nor initialise PETSc or MPI: under mpirun only rank 0 writes run.json."""
    code = ("import sys; from alefsi.output.provenance import version_line, provenance; version_line(); "
            f"provenance(); assert {mod!r} not in sys.modules")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_version_line_format_is_parseable():
    from alefsi.output.provenance import version_line
    assert re.match(r"^alefsi \d+\.\d+\.\d+", version_line())


def test_the_commit_is_read_from_packed_refs_and_git_is_not_run_under_mpirun(tmp_path, monkeypatch):
    """Under mpirun a fork of `git` hung the job: the commit is read from files, "dirty" is None."""
    from alefsi.output.provenance import git_commit
    git = lambda *a: subprocess.run(["git", "-C", str(tmp_path), *a], capture_output=True,  # noqa: E731
                                    text=True, check=True)
    git("init", "-q")
    (tmp_path / "f.txt").write_text("x")
    git("add", "f.txt")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "c")
    git("pack-refs", "--all")                                  # the branch ref only in packed-refs
    head = git("rev-parse", "HEAD").stdout.strip()
    assert git_commit(tmp_path) == {"commit": head, "dirty": False}
    monkeypatch.setenv("OMPI_COMM_WORLD_SIZE", "2")
    monkeypatch.setattr(subprocess, "run", lambda *a, **k: pytest.fail("git was run under mpirun"))
    assert git_commit(tmp_path) == {"commit": head, "dirty": None}
