"""One run writer for every method: the same core summary keys (provenance, SI units, RMSEs, the
reduced arrays) and the same files, whatever the method; each method adds only its listed extras."""
import json

import numpy as np
import pytest

pytest.importorskip("dolfin")

from alefsi.case import Case, preset  # noqa: E402
from alefsi.output.rundir import read_run_input  # noqa: E402
from alefsi.output.summary import CORE_KEYS, EXTRAS  # noqa: E402
from alefsi.pipeline.methods import METHODS, run  # noqa: E402
from theory.params import paper_physical  # noqa: E402

pytestmark = pytest.mark.dolfin


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Every method on the paper's case (2, 1) given in physical units (so that `si` is filled)."""
    case = Case.from_physical(paper_physical(2.0, 1.0))
    out = {}
    for method in METHODS:
        d = tmp_path_factory.mktemp(method)
        num = preset("tiny", cycles=1) if method == "time" else preset("tiny")
        res = run(method, case, num, out=d / "run", quiet=True)
        out[method] = (d / "run", res)
    return out


def test_every_method_writes_the_same_core_summary(runs):
    for method, (d, res) in runs.items():
        s = json.loads((d / "summary.json").read_text())
        assert set(s) == set(CORE_KEYS) | set(EXTRAS[method]), method
        assert s["method"] == method
        assert s["provenance"]["alefsi"] and s["provenance"]["versions"]["dolfin"]
        assert s["si"] is not None and len(s["si"]["P_mean_Pa"]) == len(s["Z"])
        assert np.isfinite(s["rmse"]["rmse_P1"]) and np.isfinite(s["Q1_in_sim"])
        for k in ("Z", "P1_sim", "P0_sim_re", "P0_sim_im", "UY1_sim", "UZ1_sim", "UY_T0_sim",
                  "UZ_T0_sim"):
            assert len(s[k]) == len(s["Z"]) == preset("tiny").n_stations, (method, k)
        assert res.summary["key"] == s["key"]


def test_every_method_writes_the_same_files_and_its_inputs(runs):
    for method, (d, _) in runs.items():
        names = {p.name for p in d.iterdir()}
        assert {"run.json", "run.log", "summary.json", "series.npz", "snapshot_T0.npz"} <= names
        assert "checkpoint.npz" not in names
        case, num, m = read_run_input(d)
        assert m == method and case.groups.Wo == pytest.approx(2.0, rel=1e-5)     # the SI values
        with np.load(d / "series.npz") as z:
            assert z["P"].shape[1] == num.n_stations and z["Z"].size == num.n_stations
        with np.load(d / "snapshot_T0.npz") as z:
            assert z["p"].size == z["coordinates"].shape[0]


def test_every_method_reports_the_mesh_with_the_same_keys(runs):
    keys = {m: set(res.summary["mesh"]) for m, (_, res) in runs.items()}
    assert len({frozenset(k) for k in keys.values()}) == 1, keys
    assert {"cells", "cells_fluid", "cells_solid", "hmin", "hmax", "mpi_ranks"} <= keys["time"]


@pytest.mark.parametrize("method", list(METHODS))
def test_the_python_api_runs_every_method_loads_it_back_and_refuses_a_second_run(tmp_path, method):
    """alefsi.simulate(case, numerics, method=M, out=DIR) for every method; alefsi.load(DIR) gives the
    returned arrays back; a second call into DIR is the user's mistake (InputError) and leaves the
    finished run's summary.json byte for byte."""
    import alefsi
    from alefsi.errors import InputError
    num = preset("tiny", cycles=1) if method == "time" else preset("tiny")
    case = Case.paper(2.0, 1.0)
    res = alefsi.simulate(case, num, method=method, out=tmp_path / "run", quiet=True)
    back = alefsi.load(tmp_path / "run")
    for attr in ("Z", "P1_sim", "P0_sim", "UY1_sim", "UZ1_sim", "UY_T0", "UZ_T0", "P", "Q_in"):
        assert np.array_equal(getattr(back, attr), getattr(res, attr)), attr
    assert back.summary["method"] == method and back.steps_per_cycle == res.steps_per_cycle
    before = (tmp_path / "run" / "summary.json").read_bytes()
    with pytest.raises(InputError, match="holds a finished run"):
        alefsi.simulate(case, num, method=method, out=tmp_path / "run", quiet=True)
    assert (tmp_path / "run" / "summary.json").read_bytes() == before


def test_the_python_api_refuses_what_a_method_cannot_honour(tmp_path):
    """The library's rules are the CLI's (alefsi.config.validate.check_run): nothing is written."""
    import alefsi
    from alefsi.errors import InputError
    flow = Case.from_dimensionless(2.0, 1.0, control="flow")
    with pytest.raises(InputError, match="reuse-lu"):        # flow control needs the kept LU
        alefsi.simulate(flow, preset("tiny"), method="time", out=tmp_path / "a")
    with pytest.raises(InputError, match="write_published_layout"):
        alefsi.simulate(Case.paper(2.0, 1.0), preset("tiny", write_published_layout=True),
                        method="perturbation", out=tmp_path / "b")
    with pytest.raises(InputError, match="method must be one of"):
        alefsi.simulate(Case.paper(2.0, 1.0), preset("tiny"), method="bogus", out=tmp_path / "c")
    assert not any((tmp_path / n).exists() for n in "abc")


def test_an_interrupted_overwrite_keeps_the_finished_run_and_a_finished_one_replaces_it(tmp_path,
                                                                                        monkeypatch):
    """--overwrite builds the new run beside the old one (DIR/.overwrite): Ctrl-C (or a failure)
    before it has finished leaves the finished run's files as they were and its own log as
    run.log.unfinished; a finished overwrite replaces the run and leaves no stage behind."""
    import alefsi
    from alefsi.perturbation import solver as psolver
    d = tmp_path / "run"
    case, num = Case.paper(2.0, 1.0), preset("tiny")
    alefsi.simulate(case, num, method="perturbation", out=d, quiet=True)
    files = {p.name: p.read_bytes() for p in d.iterdir() if p.is_file() and p.name != "run.log"}

    def interrupted(self):
        raise KeyboardInterrupt
    with monkeypatch.context() as m:
        m.setattr(psolver.PerturbationSolver, "solve", interrupted)
        with pytest.raises(KeyboardInterrupt):
            alefsi.simulate(Case.paper(3.0, 1.0), num, method="perturbation", out=d, quiet=True,
                            overwrite=True)
    now = {p.name: p.read_bytes() for p in d.iterdir() if p.is_file() and p.name not in
           ("run.log", "run.log.unfinished")}
    assert now == files
    assert not (d / ".overwrite").exists()
    assert "INTERRUPTED" in (d / "run.log.unfinished").read_text()
    res = alefsi.simulate(Case.paper(3.0, 1.0), num, method="perturbation", out=d, quiet=True,
                          overwrite=True)
    s = json.loads((d / "summary.json").read_text())
    assert s["case"]["dimensionless"]["Wo"] == pytest.approx(3.0, rel=1e-5)
    assert np.array_equal(alefsi.load(d).P1_sim, res.P1_sim) and res.run_dir == d
    assert not (d / ".overwrite").exists()
    assert read_run_input(d)[0].groups.Wo == pytest.approx(3.0, rel=1e-5)


@pytest.mark.parametrize("method", ["perturbation", "harmonic-balance"])
def test_frequency_domain_methods_write_fields_at_phases_that_dolfin_reads_back(tmp_path, method):
    """--xdmf-phases 0,3.1416: one XDMF file per phase and one of the cycle mean, in dolfin's checkpoint
    format on the deformed mesh; read back, the fields are the periodic state at those phases (the
    run's own T = 0 snapshot and its interface displacement at T = pi from series.npz)."""
    import subprocess
    import sys

    import dolfin
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "alefsi.cli", "simulate", "--Wo", "2", "--gamma", "1",
                        "--beta", "0.01", "--preset", "tiny", "--method", method, "--xdmf-phases",
                        "0,3.1416", "--no-compare", "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    names = sorted(p.name for p in out.glob("fields_*.xdmf"))
    assert names == ["fields_T0.0000.xdmf", "fields_T3.1416.xdmf", "fields_mean.xdmf"]
    with np.load(out / "snapshot_T0.npz") as z:
        snap = {k: z[k] for k in z.files}
    mesh = dolfin.Mesh()
    with dolfin.XDMFFile(str(out / "fields_T0.0000.xdmf")) as f:
        f.read(mesh)
    # the file's mesh is the deformed one: reference vertices + the snapshot's displacement
    assert np.allclose(mesh.coordinates(), snap["coordinates"] + np.column_stack([snap["uz"], snap["uy"]]),
                       atol=1e-12 * np.abs(snap["coordinates"]).max())
    P1, V2 = dolfin.FunctionSpace(mesh, "CG", 1), dolfin.VectorFunctionSpace(mesh, "CG", 1)
    p, u = dolfin.Function(P1), dolfin.Function(V2)
    with dolfin.XDMFFile(str(out / "fields_T0.0000.xdmf")) as f:
        f.read_checkpoint(p, "pressure", 0)
        f.read_checkpoint(u, "displacement", 0)
    assert np.allclose(p.compute_vertex_values(mesh), snap["p"], atol=1e-10 * np.abs(snap["p"]).max())
    uu = u.compute_vertex_values(mesh).reshape(2, -1)
    assert np.allclose(uu[1], snap["uy"], atol=1e-10 * np.abs(snap["uy"]).max())
    # at T = pi the first harmonic has changed sign: the interface displacement differs from T = 0
    with dolfin.XDMFFile(str(out / "fields_T3.1416.xdmf")) as f:
        f.read_checkpoint(u, "displacement", 0)
    assert np.abs(u.compute_vertex_values(mesh).reshape(2, -1)[1] + snap["uy"]).max() < \
        0.2 * np.abs(snap["uy"]).max()
