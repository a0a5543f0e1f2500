"""Run cache and figure pipeline on tiny simulations: parallel prefetch, reuse, rendering."""
import pytest

dolfin = pytest.importorskip("dolfin")

from alefsi.figures import fig05, fig11  # noqa: E402
from alefsi.pipeline.runcache import RunCache  # noqa: E402

pytestmark = [pytest.mark.dolfin]

CASES = [(1.0, 0.5), (2.0, 1.0)]


def test_prefetch_in_parallel_then_reuse_and_render(tmp_path):
    rc = RunCache(tmp_path / "runs", preset="tiny", progress=False)
    rc.prefetch(CASES, jobs=2)
    assert len(rc.computed) == 2 and not rc.reused
    for Wo, g in CASES:
        s = rc.get(Wo, g)
        assert s["case"]["dimensionless"]["Wo"] == pytest.approx(Wo, rel=1e-5)
        assert "snapshot" in s and s["series_P"].shape[1] == len(s["Z"])
    # a second cache on the same folder computes nothing
    rc2 = RunCache(tmp_path / "runs", preset="tiny", progress=False)
    rc2.prefetch(CASES, jobs=2)
    assert not rc2.computed and len(rc2.reused) == 2
    # a different preset is a different key (no silent reuse across numerics)
    assert RunCache(tmp_path / "runs", preset="quick").run_dir(1.0, 0.5) != rc.run_dir(1.0, 0.5)
    files = fig05.render({"simulation": {"cases": [list(c) for c in CASES]}}, rc2, tmp_path / "f")
    assert sorted(f.name for f in files) == ["fig05.csv", "fig05.pdf", "fig05.png"]
    assert all(f.exists() and f.stat().st_size > 0 for f in files)
    files = fig11.render({"simulation": {"gammas": [0.5], "Wos": [1.0]}}, rc2, tmp_path / "f")
    csv = (tmp_path / "f" / "fig11.csv").read_text()
    assert "simulation" in csv and "theory" in csv
