"""Archives: a synthetic data set in the published per-step CSV layout is reduced exactly; bundles
round-trip and detect tampering.  No dolfin needed."""
import json
import zipfile

import numpy as np
import pytest

import theory
from alefsi import archive
from alefsi.cli import main
from theory.params import paper_physical

WO, GAMMA = 2.0, 1.0


def write_published(folder, spc=40, first_cycle=4, n_st=500, header=True, with_z=True):
    """Synthetic run in the published layout: theory primary + beta * streaming fields, SI units."""
    pc = paper_physical(WO, GAMMA)
    d = pc.dimensionless()
    Z = np.linspace(0, 1, n_st)
    th = theory.for_case(d, Z=Z)
    beta, p0, h0 = d.beta, pc.p0, pc.h0
    folder.mkdir(parents=True, exist_ok=True)
    for n in range(first_cycle * spc + 1, (first_cycle + 1) * spc + 1):
        T = 2 * np.pi * n / spc
        e = np.exp(1j * T)
        p = p0 * (np.real(th["P0a"] * e) + beta * th["P1"])
        uy = beta * h0 * (np.real(th["UY0a"] * e) + beta * th["UY1"])
        uz = beta * h0 * (np.real(th["UZ0a"] * e) + beta * th["UZ1"])
        z = Z * pc.l
        pm = np.column_stack([z, p]) if with_z else p[:, None]
        dd = np.column_stack([z, uz, uy]) if with_z else np.column_stack([uz, uy])
        np.savetxt(folder / f"pmean{n:06d}.csv", pm, delimiter=",",
                   header="z,p" if header else "", comments="")
        np.savetxt(folder / f"dispdata{n:06d}.csv", dd, delimiter=",",
                   header="z,uz,uy" if header else "", comments="")
        np.savetxt(folder / f"qin{n:06d}.csv", [[0.0, 0.0]], delimiter=",")
    return pc, th


@pytest.mark.parametrize("with_z,header", [(True, True), (False, False)])
def test_published_layout_is_reduced_exactly(tmp_path, with_z, header):
    pc, th = write_published(tmp_path / "run", with_z=with_z, header=header)
    d = pc.dimensionless()
    r = archive.reduce_published(tmp_path / "run", p0=pc.p0, beta=d.beta, h0=pc.h0, length=pc.l)
    assert r.meta["steps_per_cycle"] == 40
    np.testing.assert_allclose(r.Z, th["Z"], atol=1e-12)
    np.testing.assert_allclose(r.P0, th["P0a"], atol=1e-9)          # pure harmonic: exact DFT
    np.testing.assert_allclose(r.P1, th["P1"], atol=1e-6)
    np.testing.assert_allclose(r.UY1, th["UY1"], atol=1e-6)
    np.testing.assert_allclose(r.UZ1, th["UZ1"], atol=1e-6)
    np.testing.assert_allclose(r.UY_T0, np.real(th["UY0a"]) + d.beta * th["UY1"], atol=1e-9)


def test_published_layout_errors(tmp_path):
    write_published(tmp_path / "run", spc=8)
    (tmp_path / "run" / "pmean000037.csv").unlink()
    pc = paper_physical(WO, GAMMA)
    kw = dict(p0=pc.p0, beta=0.0034, h0=pc.h0, length=pc.l)
    with pytest.raises(ValueError, match="7 steps but steps_per_cycle = 8"):
        archive.reduce_published(tmp_path / "run", steps_per_cycle=8, **kw)
    with pytest.raises(ValueError, match="contiguous"):         # last 4 files: 36, 38, 39, 40
        archive.reduce_published(tmp_path / "run", steps_per_cycle=4, **kw)
    with pytest.raises(ValueError, match="need pmean"):
        archive.reduce_published(tmp_path, p0=1, beta=1, h0=1, length=1)


def test_compare_cli_on_synthetic_archive(tmp_path, capsys):
    write_published(tmp_path / "run")
    code = main(["compare", str(tmp_path / "run"), "--case", str(WO), str(GAMMA),
                 "--plot", str(tmp_path / "c.png")])
    out = capsys.readouterr().out
    assert code == 0 and (tmp_path / "c.png").exists()
    row = next(ln for ln in out.splitlines() if ln.startswith("| P1 = <P>/beta"))
    assert float(row.split("|")[2]) < 1e-5            # the archive is the theory itself
    assert main(["compare", str(tmp_path / "run")]) == 2   # published layout without --case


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
         "case": {"dimensionless": pc.dimensionless().as_dict()}, "steps": 10}
    (d / "summary.json").write_text(json.dumps(s))
    return d, th


def test_bundle_roundtrip_and_tamper_detection(tmp_path, capsys):
    d, th = _fake_run(tmp_path)
    assert main(["archive", str(d), "--out", str(tmp_path / "b.zip")]) == 0
    r = archive.read_bundle(tmp_path / "b.zip")
    np.testing.assert_array_equal(r.P1, th["P1"])
    assert r.meta["case"]["dimensionless"]["Wo"] == pytest.approx(WO, rel=1e-5)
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
