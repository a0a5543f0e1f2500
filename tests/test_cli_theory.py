"""`alefsi theory ...`: JSON/CSV outputs, exit codes, and no dolfin import."""
import csv
import json
import subprocess
import sys

import pytest

import theory
from alefsi.cli import main


def run(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_streaming_json(capsys):
    code, out, _ = run(["theory", "streaming", "--Wo", "5", "--gamma", "0.1", "--theta", "0.0014",
                        "--vartheta", "0.0026", "--json"], capsys)
    assert code == 0
    d = json.loads(out)
    for key in ("kappa_re", "kappa_im", "Q1", "Q1_slip", "Q1_inertia", "Z", "P1"):
        assert key in d
    assert len(d["Z"]) == 201 and len(d["P1"]) == 201
    ref = theory.streaming(5.0, 0.1, 0.0014, 0.0026)
    assert d["Q1"] == pytest.approx(float(ref.Q1), rel=1e-12)
    assert d["Q1"] == pytest.approx(d["Q1_slip"] + d["Q1_inertia"], rel=1e-12)
    assert complex(d["kappa_re"], d["kappa_im"]) == pytest.approx(complex(ref.kappa))


def test_streaming_sweep_csv(tmp_path, capsys):
    f = tmp_path / "sweep.csv"
    code, _, err = run(["theory", "streaming", "--Wo", "0.1:10:50", "--gamma", "0.5,1.0",
                        "--out", str(f)], capsys)
    assert code == 0 and "100 rows" in err
    rows = list(csv.DictReader(open(f)))
    assert len(rows) == 100
    r = rows[0]
    assert float(r["Wo"]) == pytest.approx(0.1) and float(r["gamma"]) == pytest.approx(0.5)
    th, vth = theory.params.paper_foundation(0.5)
    assert float(r["Q1"]) == pytest.approx(float(theory.streaming(0.1, 0.5, th, vth, Z=[0, 1]).Q1), rel=1e-9)


def test_primary_json(capsys):
    code, out, _ = run(["theory", "primary", "--Wo", "2", "--gamma", "1", "--json", "--nz", "11"], capsys)
    d = json.loads(out)
    assert code == 0 and len(d["P0a_re"]) == 11
    assert d["P0a_re"][0] == pytest.approx(1.0) and d["P0a_re"][-1] == pytest.approx(0.0, abs=1e-14)


def test_params_paper(capsys):
    code, out, _ = run(["theory", "params", "--paper", "2", "1"], capsys)
    d = json.loads(out)["dimensionless"]
    assert code == 0 and d["gamma"] == pytest.approx(1.0, rel=2e-3) and d["Wo"] == pytest.approx(2.0)


@pytest.mark.parametrize("argv,word", [
    (["theory", "streaming", "--Wo", "-1", "--gamma", "1"], "Wo"),
    (["theory", "streaming", "--Wo", "a:b", "--gamma", "1"], "range"),
    (["theory", "streaming", "--Wo", "1:2:3", "--gamma", "1", "--json"], "single"),
    (["theory", "params", "--h0", "1e-5"], "missing"),
    (["theory", "params", "--h0", "1", "--b0", "1", "--l", "10", "--nu", "0.7", "--rho-f", "1",
      "--mu-f", "1", "--omega", "1", "--E", "1", "--p0", "1"], "nu"),
])
def test_usage_errors_exit_2(argv, word, capsys):
    code, _, err = run(argv, capsys)
    assert code == 2 and word in err and err.count("\n") == 1


def test_theory_cli_does_not_import_dolfin():
    code = ("import sys; from alefsi.cli import main; "
            "main(['theory','streaming','--Wo','2','--gamma','1','--nz','5']); "
            "assert 'dolfin' not in sys.modules and 'ufl' not in sys.modules, 'dolfin imported'")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    r = subprocess.run([sys.executable, "-c", "import theory, sys; assert 'dolfin' not in sys.modules"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
