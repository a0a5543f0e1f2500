"""The published script's theory through the commands (issue 11): `alefsi theory --variant`, the
figures' [variant] tables and --theory, and the CSV column saying which variant a figure shows.
Theory-only (no dolfin)."""
import csv
import json

import numpy as np
import pytest

import theory
from alefsi.cli import main
from theory.params import paper_foundation


def _json(capsys, *args):
    assert main(list(args)) == 0
    return json.loads(capsys.readouterr().out)


def test_theory_command_takes_the_variant_and_the_published_quadrature(capsys):
    th, vth = paper_foundation(1.0)
    for v in ("paper", "published-script"):
        out = _json(capsys, "theory", "streaming", "--Wo", "2", "--gamma", "1", "--variant", v, "--json")
        assert out["Q1"] == pytest.approx(float(theory.streaming(2.0, 1.0, th, vth, variant=v).Q1), rel=1e-12)
        assert out["variant"] == v
    p, s = (_json(capsys, "theory", "primary", "--Wo", "2", "--gamma", "1", "--variant", v, "--json")
            for v in ("paper", "published-script"))
    assert p["kappa_im"] != pytest.approx(s["kappa_im"], rel=1e-3)     # the vartheta term matters
    q = _json(capsys, "theory", "streaming", "--Wo", "2", "--gamma", "1", "--quadrature", "published",
              "--json")
    assert len(q["Z"]) == 50 and q["quadrature"] == "published"


def test_figures_say_which_variant_they_show_and_take_another(tmp_path):
    from alefsi import figures
    assert figures.figure_variant(figures.load_spec(12)) == ("published-script", "neohookean")
    assert figures.figure_variant(figures.load_spec(3)) == ("paper", "neohookean")
    rows = {}
    for v in ("paper", "published-script"):
        assert main(["figure", "13", "--out", str(tmp_path / v), "--theory", v]) == 0
        with open(tmp_path / v / "fig13.csv") as fh:
            rows[v] = list(csv.DictReader(fh))
        assert {r["theory_variant"] for r in rows[v]} == {v}
    y = {v: np.array([float(r["y"]) for r in rs]) for v, rs in rows.items()}
    assert y["paper"].shape == y["published-script"].shape
    assert np.abs(y["paper"] - y["published-script"]).max() > 1e-4


def test_unknown_theory_variant_is_refused(capsys):
    code = main(["theory", "streaming", "--Wo", "2", "--gamma", "1", "--variant", "nope"])
    assert code == 2 and "--variant" in capsys.readouterr().err        # argparse: one line, exit 2
