"""Archives (issue 13, item 6): synthetic data sets in the published per-step layout, written as the
published script writes them (np.savetxt "%.18e", ",", no header; file C holds t = (C + 1) Dt), are
reduced exactly -- with the phase of every file, the flow rates and the velocity profiles -- and
every malformed file is refused naming it.  Bundles round-trip and detect tampering.  No dolfin.

Expected values come from the theory (theory.for_case, theory.primary, theory.womersley), never
from the reader under test."""
import json
import zipfile

import numpy as np
import pytest

import theory
from alefsi.cli import main
from alefsi.data import archive
from theory.params import paper_physical

WO, GAMMA = 2.0, 1.0
SPC = 40


def _fields(pc, n_st, n_y):
    d = pc.dimensionless()
    Z = np.linspace(0, 1, n_st)
    th = theory.for_case(d, Z=Z)
    pr = theory.primary(d.Wo, d.gamma, d.theta, d.vartheta, Z=[0.0, 0.5, 1.0])
    Y = np.linspace(0, 1, n_y)
    phi = theory.womersley.profiles(d.Wo, Y)[0]
    vz0 = {k: phi * (-dp) for k, dp in zip(("In", "Mid", "Out"), pr.dP0a)}
    return d, th, pr, Y, vz0


def write_published(folder, first=4 * SPC - 1, n=SPC + 1, spc=SPC, n_st=101, n_y=351, qin=True,
                    vdata=True):
    """Counts first..first+n-1; count C is the state at T = 2 pi (C + 1)/spc (theory primary + beta
    times the streaming fields), in SI units; the default starts at phase 0 and ends at 2 pi."""
    pc = paper_physical(WO, GAMMA)
    d, th, pr, Y, vz0 = _fields(pc, n_st, n_y)
    b, p0, u, q, v = d.beta, pc.p0, pc.displacement_scale, pc.flux_scale, pc.velocity_scale
    folder.mkdir(parents=True, exist_ok=True)
    save = lambda name, a: np.savetxt(folder / name, np.atleast_2d(a), delimiter=",")  # noqa: E731
    for c in range(first, first + n):
        e = np.exp(2j * np.pi * (c + 1) / spc)
        save(f"pmean{c:06d}.csv", (p0 * (np.real(th["P0a"] * e) + b * th["P1"]))[:, None])
        uy = u * (np.real(th["UY0a"] * e) + b * th["UY1"])
        uz = u * (np.real(th["UZ0a"] * e) + b * th["UZ1"])
        save(f"dispdata{c:06d}.csv", np.column_stack([uz, uy]))
        if qin:
            qi = q * (np.real(pr.Q0a[0] * e) + b * th["Q1"])
            qo = q * (np.real(pr.Q0a[-1] * e) + b * th["Q1"])
            # reference-normal columns deliberately off by 1 %: the reader must take the Nanson ones
            save(f"qin{c:06d}.csv", [[-1.01 * qi, -qi, 1.01 * qo, qo]])
        for k, prof in vz0.items() if vdata else ():
            save(f"vData{k}{c:06d}.csv", np.column_stack([v * np.real(prof * e), np.zeros(n_y)]))
    return pc, d, th, pr, Y, vz0


def test_published_layout_is_reduced_with_the_published_time_convention(tmp_path):
    pc, d, th, pr, Y, vz0 = write_published(tmp_path / "run")
    r = archive.reduce_published(tmp_path / "run", pc, steps_per_cycle=SPC)
    # 41 files, phases 0..2 pi: the first 40 (as the published plotting script), file 159 at T = 0
    assert r.meta["steps"] == [4 * SPC - 1, 5 * SPC - 2]
    assert r.meta["phase_of_first_step"] == pytest.approx(2 * np.pi * 4)
    np.testing.assert_allclose(r.Z, th["Z"], atol=1e-12)
    # a pure harmonic: the DFT is exact; with file C at t = C Dt it would be off by exp(2 pi i/40)
    np.testing.assert_allclose(r.P0, th["P0a"], atol=1e-9)
    np.testing.assert_allclose(r.P1, th["P1"], atol=1e-6)
    np.testing.assert_allclose(r.UY1, th["UY1"], atol=1e-6)
    np.testing.assert_allclose(r.UZ1, th["UZ1"], atol=1e-6)
    np.testing.assert_allclose(r.UY_T0, np.real(th["UY0a"]) + d.beta * th["UY1"], atol=1e-9)
    np.testing.assert_allclose(r.UZ_T0, np.real(th["UZ0a"]) + d.beta * th["UZ1"], atol=1e-9)
    # flow rates: Nanson columns, inlet sign flipped (flow in +z positive)
    assert r.Q0_in == pytest.approx(complex(pr.Q0a[0]), abs=1e-9)
    assert r.Q0_out == pytest.approx(complex(pr.Q0a[-1]), abs=1e-9)
    assert r.Q1_in == pytest.approx(th["Q1"], rel=1e-6) and r.Q1_out == pytest.approx(th["Q1"], rel=1e-6)
    # the mid-channel velocity profile's first harmonic = the Womersley profile
    np.testing.assert_allclose(r.Y, Y)
    for name, k in (("in", "In"), ("mid", "Mid"), ("out", "Out")):
        np.testing.assert_allclose(r.VZ0[name], vz0[k], atol=1e-9)


def test_a_window_that_does_not_start_at_phase_zero_keeps_the_phases(tmp_path):
    pc, d, th, *_ = write_published(tmp_path / "run", first=4 * SPC + 6, n=SPC, qin=False, vdata=False)
    r = archive.reduce_published(tmp_path / "run", pc, steps_per_cycle=SPC)
    np.testing.assert_allclose(r.P0, th["P0a"], atol=1e-9)
    # T = 0 is count 199 (t = 200 Dt = 5 periods), the 34th file of the window
    np.testing.assert_allclose(r.UY_T0, np.real(th["UY0a"]) + d.beta * th["UY1"], atol=1e-9)
    assert r.Q0_in is None and r.VZ0 == {}


def _one_cycle(tmp_path, **kw):
    run = tmp_path / "run"
    write_published(run, n=SPC, qin=kw.pop("qin", False), vdata=False, **kw)
    return run


@pytest.mark.parametrize("content,match", [
    ("nan\n" + "1.0\n" * 100, r"pmean000160\.csv, line 1: NaN or Inf"),
    ("1.0\n" * 50 + "inf\n" + "1.0\n" * 50, r"pmean000160\.csv, line 51: NaN or Inf"),
    ("1.0\n2.0\nthree\n", r"pmean000160\.csv, line 3: not a row of numbers"),
    ("1.0,2.0,3.0\n" * 101, r"pmean000160\.csv: 3 columns, expected 1 or 2"),
    ("1.0\n1.0,2.0\n", r"pmean000160\.csv: rows of 1 and 2 columns"),
    ("", r"pmean000160\.csv: no data"),
    ("1.0\n" * 100, r"pmean000160\.csv: 100 values, 101 in the cycle's first step"),
])
def test_malformed_published_files_are_refused_naming_the_file(tmp_path, content, match):
    run = _one_cycle(tmp_path)
    (run / "pmean000160.csv").write_text(content)
    with pytest.raises(ValueError, match=match):
        archive.reduce_published(run, paper_physical(WO, GAMMA), steps_per_cycle=SPC)


def test_a_header_line_is_allowed_but_a_nan_row_is_not_a_header(tmp_path):
    f = tmp_path / "a.csv"
    f.write_text("z,p\n0,1\n1,2\n")
    assert archive.read_csv(f).shape == (2, 2)
    f.write_text("nan,nan\n0,1\n")
    with pytest.raises(ValueError, match="line 1: NaN or Inf"):
        archive.read_csv(f)


def test_missing_steps_and_partial_optional_files(tmp_path):
    run = _one_cycle(tmp_path, qin=True)
    pc = paper_physical(WO, GAMMA)
    (run / "qin000170.csv").unlink()
    with pytest.raises(ValueError, match=r"qin000170\.csv is missing \(1 of the cycle's 40"):
        archive.reduce_published(run, pc, steps_per_cycle=SPC)
    (run / "pmean000170.csv").unlink()
    with pytest.raises(ValueError, match=r"28 consecutive steps \(of 39 .* need one cycle of 40"):
        archive.reduce_published(run, pc, steps_per_cycle=SPC)
    with pytest.raises(ValueError, match="not a published-layout folder"):
        archive.reduce_published(tmp_path, pc)


def test_a_z_column_must_be_in_metres(tmp_path):
    pc = paper_physical(WO, GAMMA)
    run = _one_cycle(tmp_path)
    for f in run.glob("pmean*.csv"):
        p = np.loadtxt(f, delimiter=",")
        np.savetxt(f, np.column_stack([np.linspace(0, pc.l, p.size), p]), delimiter=",")
    r = archive.reduce_published(run, pc, steps_per_cycle=SPC)          # metres: accepted
    np.testing.assert_allclose(r.Z, np.linspace(0, 1, 101), atol=1e-12)
    for f in run.glob("pmean*.csv"):
        a = np.loadtxt(f, delimiter=",")
        a[:, 0] /= pc.l                                                 # scaled: Z = z/l
        np.savetxt(f, a, delimiter=",")
    with pytest.raises(ValueError, match=r"z looks scaled as Z = z/l .* rather than in metres"):
        archive.reduce_published(run, pc, steps_per_cycle=SPC)


def test_compare_cli_on_synthetic_archive(tmp_path, capsys):
    pc, *_ = write_published(tmp_path / "run")
    plot = tmp_path / "plots" / "c.png"                                 # a missing folder is made
    code = main(["compare", str(tmp_path / "run"), "--case", str(WO), str(GAMMA), "--steps-per-cycle",
                 str(SPC), "--plot", str(plot)])
    out = capsys.readouterr().out
    assert code == 0 and plot.stat().st_size > 1000
    rows = {ln.split("|")[1].strip(): float(ln.split("|")[2]) for ln in out.splitlines()
            if ln.startswith("| ") and not ln.startswith("| RMS")}
    assert rows["P1 = <P>/beta"] < 1e-5                               # the archive is the theory
    assert rows["Q0 inlet (first harmonic of Q)"] < 1e-8
    assert rows["<Q>/beta outlet (theory <Q1>)"] < 1e-5
    assert rows["V_Z(Y) first harmonic, mid"] < 1e-8
    # the same case given by its dimensional values: the same table
    dims = ["--h0", repr(pc.h0), "--b0", repr(pc.b0), "--l", repr(pc.l), "--E", repr(pc.E), "--nu",
            repr(pc.nu), "--rho-f", repr(pc.rho_f), "--mu-f", repr(pc.mu_f), "--omega", repr(pc.omega),
            "--p0", repr(pc.p0)]
    assert main(["compare", str(tmp_path / "run"), "--steps-per-cycle", str(SPC), *dims]) == 0
    assert capsys.readouterr().out.splitlines()[1:] == out.splitlines()[1:-1]
    # without a case, and with the default 350 steps per cycle: one-line usage errors
    assert main(["compare", str(tmp_path / "run")]) == 2
    assert "needs the case" in capsys.readouterr().err
    assert main(["compare", str(tmp_path / "run"), "--case", "2", "1"]) == 2
    assert "need one cycle of 350" in capsys.readouterr().err


def _fake_run(tmp_path):
    """A run folder with the summary arrays our solver writes (values from the theory)."""
    d = tmp_path / "fake"
    d.mkdir()
    Z = np.linspace(0, 1, 21)
    pc = paper_physical(WO, GAMMA)
    th = theory.for_case(pc.dimensionless(), Z=Z)
    s = {"Z": Z.tolist(), "P0_sim_re": th["P0a"].real.tolist(), "P0_sim_im": th["P0a"].imag.tolist(),
         "P1_sim": th["P1"].tolist(), "UY1_sim": th["UY1"].tolist(), "UZ1_sim": th["UZ1"].tolist(),
         "UY_T0_sim": th["UY0a"].real.tolist(), "UZ_T0_sim": th["UZ0a"].real.tolist(),
         "Q_in_harmonic": [0.1, -0.2], "Q_out_harmonic": [0.05, 0.01], "Q1_in_sim": 0.09,
         "Q1_out_sim": 0.091, "case": {"dimensionless": pc.dimensionless().as_dict()}, "steps": 10}
    (d / "summary.json").write_text(json.dumps(s))
    return d, th


def test_bundle_roundtrip_and_tamper_detection(tmp_path, capsys):
    d, th = _fake_run(tmp_path)
    assert main(["archive", str(d), "--out", str(tmp_path / "b.zip")]) == 0
    r = archive.read_bundle(tmp_path / "b.zip")
    np.testing.assert_array_equal(r.P1, th["P1"])
    assert r.Q0_in == complex(0.1, -0.2) and r.Q1_out == 0.091
    assert r.meta["case"]["dimensionless"]["Wo"] == pytest.approx(WO, rel=1e-5)
    assert r.meta["written_by"]["alefsi"] and "versions" in r.meta["written_by"]
    assert not list(tmp_path.glob(".*.tmp"))                          # nothing stray
    # an existing bundle is kept unless --overwrite
    capsys.readouterr()
    assert main(["archive", str(d), "--out", str(tmp_path / "b.zip")]) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert main(["archive", str(d), "--out", str(tmp_path / "b.zip"), "--overwrite"]) == 0
    # tamper: rewrite meta.json inside the zip
    with zipfile.ZipFile(tmp_path / "b.zip") as z:
        items = {n: z.read(n) for n in z.namelist()}
    items["meta.json"] = items["meta.json"].replace(b'"steps": 10', b'"steps": 11')
    with zipfile.ZipFile(tmp_path / "t.zip", "w") as z:
        for n, b in items.items():
            z.writestr(n, b)
    with pytest.raises(ValueError, match="checksum"):
        archive.read_bundle(tmp_path / "t.zip")
    capsys.readouterr()
    assert main(["compare", str(tmp_path / "b.zip"), "--against", str(d)]) == 0
    out = capsys.readouterr().out
    row = next(ln for ln in out.splitlines() if ln.startswith("| P1 = <P>/beta"))
    assert float(row.split("|")[3]) == 0.0            # bundle vs its own run folder
    assert "| vs fake |" in out                        # a short label, not the whole path


def test_version_1_bundles_are_still_read():
    from pathlib import Path
    r = archive.read_bundle(Path(__file__).parent / "data" / "tiny_paper_Wo2_gamma1.zip")
    assert r.meta["bundle_version"] == 1 and r.Q0_in is None and r.P1.size == 33


@pytest.mark.parametrize("setup,match", [
    (lambda p: p.write_text("not a zip"), "not a zip file"),
    (lambda p: zipfile.ZipFile(p, "w").writestr("x.txt", "x"), "not a bundle of `alefsi archive`"),
])
def test_files_that_are_not_bundles(tmp_path, setup, match):
    f = tmp_path / "x.zip"
    setup(f)
    with pytest.raises(ValueError, match=match):
        archive.load_any(f)


def test_unfinished_and_damaged_run_folders(tmp_path):
    d = tmp_path / "killed"
    d.mkdir()
    (d / "run.json").write_text("{}")
    (d / "checkpoint.npz").write_bytes(b"")
    with pytest.raises(ValueError, match=r"did not finish .* --resume"):
        archive.load_any(d)
    (d / "summary.json").write_text('{"Z": [0, 1], "P1_sim": [')
    with pytest.raises(ValueError, match=r"summary\.json is not valid JSON"):
        archive.load_any(d)
    (d / "summary.json").write_text('{"Z": [0, 1]}')
    with pytest.raises(ValueError, match=r"summary\.json lacks P0_sim_re"):
        archive.load_any(d)
