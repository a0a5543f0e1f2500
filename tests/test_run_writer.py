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
