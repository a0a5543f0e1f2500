"""A device given in SI units (issue 25): the model's answer by default, flow control by --q0, the
numbers a person reads.  The glycerol-PDMS device of docs/validity.md: h0 100 um, b0 200 um,
l 10 mm, E 1.5 MPa, nu 0.49, rho 1130 kg/m^3, mu 6 mPa s, 100 Hz, p0 10 kPa."""
import json
import subprocess
import sys

import pytest

import theory
from alefsi.output.si import readable
from theory.params import PhysicalCase, flux_uL_per_min_per_mm

DEVICE = ["--h0", "100e-6", "--b0", "200e-6", "--l", "10e-3", "--E", "1.5e6", "--nu", "0.49",
          "--rho-f", "1130", "--mu-f", "6e-3", "--omega", "628.3185"]
PC = PhysicalCase(h0=100e-6, b0=200e-6, l=10e-3, E=1.5e6, nu=0.49, rho_f=1130.0, mu_f=6e-3,
                  omega=628.3185, p0=10e3)


def _alefsi(*args):
    return subprocess.run([sys.executable, "-m", "alefsi.cli", *map(str, args)], capture_output=True,
                          text=True)


def _theory_q() -> float:
    """The theory's <q> of the device [uL/min per mm] (computed here from theory/, not by the FEM)."""
    d = PC.dimensionless()
    Q1 = float(theory.streaming(d.Wo, d.gamma, d.theta, d.vartheta).Q1)
    return float(flux_uL_per_min_per_mm(Q1 * d.beta * PC.flux_scale))


def test_readable_units():
    assert readable(8.9e-11, "m") == "89 pm" and readable(9.69e-8, "m") == "96.9 nm"
    assert readable(-8.412, "Pa") == "-8.412 Pa" and readable(0.0012, "Pa") == "1.2 mPa"
    assert readable(0.4774, "uL/min per mm") == "0.4774 uL/min per mm"
    assert readable(0.0, "Pa") == "0 Pa"


def test_control_flow_with_p0_is_refused_and_q0_gives_flow_control():
    for cmd in (["theory", "streaming"], ["simulate", "--method", "perturbation", "--out", "x"]):
        r = _alefsi(*cmd, *DEVICE, "--p0", "10e3", "--control", "flow")
        assert r.returncode == 2 and "--q0" in r.stderr and "Traceback" not in r.stderr, r.stderr
    r = _alefsi("theory", "streaming", *DEVICE, "--q0", "1e-8", "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["control"] == "flow"
    r = _alefsi("theory", "streaming", *DEVICE, "--q0", "1e-8", "--control", "pressure")
    assert r.returncode == 2 and "--p0" in r.stderr


@pytest.mark.dolfin
def test_a_device_gets_the_models_answer_by_default(tmp_path):
    """No --preset: the device preset (no outlet backflow term, do-nothing ends); the net flow within
    1 % of the theory's (the backflow term made it 2.4x before, issue 25).  With --backflow the
    perturbation method splits the term's part off exactly and the JSON says which number is the
    model's: its <q> is the same within 1 %."""
    pytest.importorskip("dolfin")
    q_th = _theory_q()
    r = _alefsi("simulate", *DEVICE, "--p0", "10e3", "--method", "perturbation", "--out",
                tmp_path / "a", "--quiet", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)                     # stdout holds the JSON alone
    s = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert s["numerics"]["backflow"] is False and s["numerics"]["end_bc"] == "do-nothing"
    assert out["si"]["model"]["Q_mean_uL_min_per_mm"] == pytest.approx(q_th, rel=0.01)
    r = _alefsi("simulate", *DEVICE, "--p0", "10e3", "--method", "perturbation", "--backflow",
                "--out", tmp_path / "b", "--quiet", "--json")
    assert r.returncode == 0, r.stderr
    si = json.loads(r.stdout)["si"]
    assert si["model"]["Q_mean_uL_min_per_mm"] == pytest.approx(q_th, rel=0.01)
    assert si["with_backflow_term"]["Q_mean_uL_min_per_mm"] > 2 * q_th      # what the term does
    r = _alefsi("simulate", *DEVICE, "--p0", "10e3", "--method", "perturbation", "--backflow",
                "--out", tmp_path / "c", "--quiet")
    assert "the model's answer (the outlet backflow term's part removed)" in r.stdout


@pytest.mark.dolfin
def test_a_device_sweep_over_frequencies_in_si_units(tmp_path):
    """sweep <device> --p0 P --freq-hz LIST: one row per frequency with f_Hz and the net flow in
    uL/min per mm beside the theory's (within 1 %), the frequency-response figure; interrupted (a
    row dropped) and resumed, the same rows; --omega and the groups are refused."""
    import csv

    import numpy as np
    pytest.importorskip("dolfin")
    out = tmp_path / "s"
    args = ["sweep", *[a for a in DEVICE if a != "--omega" and a != "628.3185"], "--p0", "10e3",
            "--freq-hz", "50,100,200", "--method", "perturbation", "--quiet"]   # the device preset
    r = _alefsi(*args, "--out", out)
    assert r.returncode == 0, r.stderr
    with open(out / "sweep.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [float(x["f_Hz"]) for x in rows] == [50.0, 100.0, 200.0]
    for x in rows:
        assert float(x["Q_mean_uL_min_per_mm"]) == pytest.approx(float(x["Q_mean_theory_uL_min_per_mm"]),
                                                                rel=0.01)
    assert all((out / f"frequency_response.{e}").stat().st_size > 1000 for e in ("png", "pdf"))
    with np.load(out / "sweep_rows.npz") as z:
        full = {k: z[k] for k in z.files}
    np.savez(out / "sweep_rows.npz", **{**full, "values": full["values"][:2],
                                        "validity": full["validity"][:2],
                                        "validity_reasons": full["validity_reasons"][:2]})
    r = _alefsi("sweep", "--resume", out, "--quiet")
    assert r.returncode == 0, r.stderr
    with np.load(out / "sweep_rows.npz") as z:
        cols = list(z["columns"])
        skip = cols.index("wall_s")
        assert np.array_equal(np.delete(z["values"], skip, 1), np.delete(full["values"], skip, 1))
    for bad, word in ((["--omega", "628"], "--freq-hz"), (["--Wo", "2"], "--Wo")):
        r = _alefsi(*args, *bad, "--out", tmp_path / "x")
        assert r.returncode == 2 and word in r.stderr and "Traceback" not in r.stderr, r.stderr
    r = _alefsi("sweep", "--freq-hz", "10", "--p0", "1e3", "--out", tmp_path / "y")
    assert r.returncode == 2 and "device" in r.stderr
