"""Progress (issue 13, item 5): percentage, elapsed and ETA; a terminal bar that is silent off a
terminal; `figure N` says which simulations it will compute, with a time estimate, and `--dry-run`
stops there (no dolfin, nothing computed).  Expected strings are written out by hand."""
import io
import json
import subprocess
import sys

import numpy as np
import pytest

from alefsi.case import preset
from alefsi.output.progress import Bar, eta_text, fmt_duration
from alefsi.pipeline.plan import SECONDS_PER_STEP, SETUP_SECONDS, estimate_seconds


def test_durations_and_eta_text():
    assert [fmt_duration(s) for s in (0, 7.4, 65, 3 * 3600 + 62, 3 * 86400)] == \
        ["0:00", "0:07", "1:05", "3:01:02", "3.0 d"]
    # 30 of 120 steps after 10 s: 25 %, 30 s to go
    assert eta_text(30, 120, 10.0) == "25% (30/120 steps), elapsed 0:10, ETA 0:30"
    assert eta_text(30, 120, 10.0, at_most=True).endswith("ETA <= 0:30")
    assert eta_text(120, 120, 50.0) == "100% (120/120 steps), elapsed 0:50"     # no ETA when done
    assert eta_text(1, 4, 2.0, unit="simulations") == "25% (1/4 simulations), elapsed 0:02, ETA 0:06"


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_bar_draws_on_a_terminal_only_and_clears_itself():
    tty = _Tty()
    bar = Bar(10, "run", stream=tty, every=0.0)
    bar.update(5)
    assert "\r" in tty.getvalue() and "50% (5/10 steps)" in tty.getvalue() and "[" in tty.getvalue()
    bar.clear()
    assert tty.getvalue().endswith("\r\033[K")
    pipe = io.StringIO()                                 # not a terminal: nothing at all
    Bar(10, "run", stream=pipe, every=0.0).update(5)
    quiet = _Tty()                                       # --quiet: nothing either
    Bar(10, "run", stream=quiet, enabled=False, every=0.0).update(5)
    assert pipe.getvalue() == "" and quiet.getvalue() == ""


def test_estimates_are_the_documented_cost_per_step_times_the_steps():
    fast = preset("fast")                               # at most 4 cycles x 50 steps, 0.15 s/step
    s, how = estimate_seconds("fast", fast)
    assert s == pytest.approx(SETUP_SECONDS + 200 * 0.15) and "at most 200 steps" in how
    s, how = estimate_seconds("coarse", preset("coarse"))   # 4 x 100 steps, no stop tolerance
    assert s == pytest.approx(SETUP_SECONDS + 400 * 0.88) and how.startswith("400 steps")
    assert estimate_seconds("nonexistent", fast)[0] is None
    assert set(SECONDS_PER_STEP) >= {"fast", "coarse", "quick", "tiny", "paper"}


def _alefsi(*args):
    code = ("import sys; from alefsi.cli import main; rc = main(sys.argv[1:]); "
            "assert 'dolfin' not in sys.modules, 'dolfin imported'; sys.exit(rc)")
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True)


def test_figure_dry_run_lists_the_simulations_and_the_estimate(tmp_path):
    r = _alefsi("figure", "5", "--out", str(tmp_path / "out"), "--dry-run")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0] == "figure 5: 3 simulations (preset fast): 3 to compute, 0 cached"
    assert lines[1] == "  to compute: Wo=1 gamma=0.5, Wo=2 gamma=1, Wo=3 gamma=1.5"
    # 3 x (2 s setup + 200 steps x 0.15 s) = 96 s
    assert lines[2].startswith("  estimated 1:36 (0:32 each: at most 200 steps x 0.15 s")
    assert not (tmp_path / "out").exists()                  # nothing computed, nothing written
    r = _alefsi("figure", "2", "--out", str(tmp_path / "out"), "--dry-run")
    assert r.returncode == 0 and r.stdout.strip() == "figure 2: theory only, no simulation"
    # Fig. 14 runs no time-domain simulation but 2 x 24 x 4 perturbation-FEM cases (at 1.1 s each)
    r = _alefsi("figure", "14", "--out", str(tmp_path / "out"), "--dry-run")
    assert r.returncode == 0 and r.stdout.strip() == (
        "figure 14: 192 perturbation-FEM cases (periodic state; bench/results/perturbation.md: 96 in "
        "104 s): 192 to compute, about 1.1 s each: 3:31 at most")


def test_figure_plan_sees_cached_runs(tmp_path):
    from alefsi.pipeline.runcache import RunCache
    cache = RunCache(tmp_path / "out" / "runs", preset="fast")
    d = cache.run_dir(2.0, 1.0)
    d.mkdir(parents=True)
    (d / "summary.json").write_text(json.dumps({"Z": [0, 1]}))
    np.savez(d / "series.npz", P=np.zeros((2, 2)))
    r = _alefsi("reproduce", "--out", str(tmp_path / "out"), "--dry-run", "--jobs", "2")
    assert r.returncode == 0, r.stderr
    first = r.stdout.splitlines()[0]
    assert first.startswith("reproduce: ") and "cached" in first
    n_all = int(first.split(": ")[1].split()[0])
    assert first.endswith(f"{n_all - 1} to compute, 1 cached")
    assert "cached: Wo=2 gamma=1" in r.stdout and "2 at a time" in r.stdout
