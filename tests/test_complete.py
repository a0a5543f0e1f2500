"""Nothing half-done counts as done (issue 27): a grid is complete only when every case of its plan
has its row (an interrupted one is resumed by the same command, a figure drawn from a grid with
missing values says so), a resumed sweep writes the files an uninterrupted one writes, a full disk
is one line naming the file and what was kept, a signal at any moment is an exit code and a
resumable state, flags are not silently dropped, and the Slurm scripts run on a (fake) Slurm site.
"""
import csv
import errno
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from alefsi.cli import main
from alefsi.pipeline import sweep as sweeps
from alefsi.pipeline.runcache import RunCache

ROOT = Path(__file__).resolve().parents[1]
ENV = dict({k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_", "PMI_"))},
           PYTHONPATH=str(ROOT))
PY = [sys.executable, "-m", "alefsi.cli"]
ALEFSI = str(Path(sys.executable).parent / "alefsi")


def alefsi(*argv, timeout=600, **kw):
    return subprocess.run([*PY, *map(str, argv)], capture_output=True, text=True, timeout=timeout,
                          env=ENV, **kw)


def _wait_for(pred, timeout=300.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if pred():
            return True
        time.sleep(0.05)
    return False


def _npz_rows(folder) -> int:
    try:
        with np.load(Path(folder) / sweeps.SWEEP_ROWS) as z:
            return z["values"].shape[0]
    except (OSError, ValueError, KeyError):
        return 0


def _no_traceback(text: str) -> None:
    assert "Traceback" not in text and "Exception ignored" not in text, text[-3000:]


# --------------------------------------------------------------------------- grids: fixtures
def _fake_grid(runs, grid, keep=None, failed=()):
    """The cache folder of `grid` (RunCache.grid's arguments) written as the sweep would write it,
    with made-up numbers: rows of its first `keep` cases; the cases at the indices `failed` failed."""
    g = dict(grid)
    base = {k: g.pop(k) for k in ("Wos", "gammas")}
    method, beta, eps = g.pop("method", "perturbation"), g.pop("beta", 0.0034), g.pop("eps", None)
    g.pop("profiles", None)
    folder = runs.grid_folder(**grid)
    inputs = sweeps._inputs(base["Wos"], base["gammas"], method, runs.numerics().with_(**g), beta, eps,
                            "pressure")
    folder.mkdir(parents=True)
    (folder / sweeps.SWEEP_INPUT).write_text(json.dumps(inputs))
    rows = []
    for i, (Wo, gamma) in enumerate(sweeps.plan_grid(inputs)[:keep]):
        bad = i in failed
        row = {k: float("nan") if bad else 0.01 * (1 + i % 7) for k in sweeps.NUMERIC_COLUMNS}
        row.update(Wo=Wo, gamma=gamma, beta=beta, validity="failed" if bad else "ok",
                   validity_reasons="SolverError: made up" if bad else "",
                   Z_profile=np.linspace(0, 1, 5), P1_profile=np.full(5, np.nan if bad else 0.1))
        rows.append(row)
    sweeps._write_rows(rows, folder)
    return folder


def test_a_grid_is_complete_only_with_every_case_of_its_plan(tmp_path, capsys):
    from alefsi import figures
    from alefsi.pipeline.reproduce import plan_tasks
    runs = RunCache(tmp_path / "out" / "runs", preset="tiny")
    a, b = figures.grids(14)                                     # 96 cases each
    _fake_grid(runs, a)                                          # complete
    _fake_grid(runs, b, keep=25)                                 # interrupted after 25 cases
    assert runs.grid_status(**a) == (96, 96) and runs.grid_status(**b) == (25, 96)
    tasks = [t for t in plan_tasks(False) if t.kind == "grid" and t.grid in (a, b)]
    assert [runs.task_done(t) for t in tasks] == [True, False]
    assert runs.task_state(tasks[1]) == "25 of 96 cases"
    argv = ["figure", "14", "--preset", "tiny", "--out", str(tmp_path / "out")]
    # --dry-run counts what is cached, not all 192 cases
    assert main(argv + ["--dry-run"]) == 0
    said = capsys.readouterr().out
    assert "192 perturbation-FEM cases" in said and "71 to compute, 121 cached" in said, said
    # drawn from the cache only: refused, naming what is missing
    assert main(argv + ["--cached-only"]) == 1
    err = capsys.readouterr().err
    assert "25 of 96 cases" in err and err.count("\n") == 1
    assert not (tmp_path / "out" / "fig14.png").exists()
    listing = alefsi("reproduce", "--all", "--preset", "tiny", "--out", tmp_path / "out", "--tasks")
    assert "(25 of 96 cases)" in listing.stdout and "no backflow term) (25 of 96 cases)" in listing.stdout


def test_a_figure_drawn_from_a_grid_with_failed_cases_says_so(tmp_path, capsys):
    from alefsi import figures
    from alefsi.pipeline.report import render_report
    runs = RunCache(tmp_path / "out" / "runs", preset="tiny")
    a, b = figures.grids(14)
    _fake_grid(runs, a)
    _fake_grid(runs, b, failed=(3, 50))
    assert main(["figure", "14", "--preset", "tiny", "--out", str(tmp_path / "out")]) == 1
    cap = capsys.readouterr()
    assert "fig14.png" in cap.out and (tmp_path / "out" / "fig14.png").stat().st_size > 0
    assert "drawn from incomplete data" in cap.err and "2 of the 96 perturbation cases" in cap.err
    assert cap.err.count("\n") == 1
    runs.grid(**b)
    assert runs.notes and "failed" in runs.notes[0]

    class Args:
        quick, preset, theory, solid = True, "tiny", None, None
    page = render_report(args=Args, figure_files=[], rows=[], summaries=[], wall=1.0, notes=runs.notes)
    assert "Incomplete data" in page and "2 of the 96 perturbation cases" in page


@pytest.mark.dolfin
def test_an_interrupted_grid_task_run_again_completes_its_rows(tmp_path):
    pytest.importorskip("dolfin")
    from alefsi.pipeline.reproduce import plan_tasks
    out = tmp_path / "out"
    i, task = next((i, t) for i, t in enumerate(plan_tasks(False)) if "grid of figure 3" in t.label)
    folder = RunCache(out / "runs", preset="tiny").grid_folder(**task.grid)
    argv = [*PY, "reproduce", "--all", "--preset", "tiny", "--out", str(out), "--task", str(i)]
    p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    for line in p.stderr:                                   # the run cache reports on stderr
        if "[sweep] 3/28" in line:
            break
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err[-2000:]
    _no_traceback(err)
    k = _npz_rows(folder)
    assert 3 <= k < 28
    before = (folder / "sweep.csv").read_text().splitlines()
    listing = alefsi("reproduce", "--all", "--preset", "tiny", "--out", out, "--tasks").stdout
    assert f"{i}: {task.label} ({k} of 28 cases)" in listing
    r = alefsi(*argv[3:])                                        # the same command again
    assert r.returncode == 0, r.stderr[-2000:]
    assert f"{k} cached" in r.stderr and f"{k} of 28 cases done before" in r.stderr
    after = (folder / "sweep.csv").read_text().splitlines()
    assert len(after) == 29 and after[:len(before)] == before    # its rows kept, the others added
    assert _npz_rows(folder) == 28
    assert f"{i}: {task.label} (cached)" in alefsi("reproduce", "--all", "--preset", "tiny", "--out",
                                                  out, "--tasks").stdout


# --------------------------------------------------------------------------- sweeps
def _sha(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@pytest.mark.dolfin
def test_a_resumed_sweep_writes_the_files_of_an_uninterrupted_one(tmp_path):
    pytest.importorskip("dolfin")
    grid = ["--Wo", "0.5:3:6", "--gamma", "0.5,1", "--preset", "tiny"]
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    r = alefsi("sweep", *grid, "--quiet", "--out", whole)
    assert r.returncode == 0, r.stderr
    p = subprocess.Popen([*PY, "sweep", *grid, "--out", str(cut)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=ENV)
    for line in p.stdout:                                   # Ctrl-C after the third case
        if line.startswith("[sweep] 3/12"):
            break
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130 and "--resume" in err, err
    assert 3 <= _npz_rows(cut) < 12 and not (cut / "sweep_map.png").exists()
    r = alefsi("sweep", "--resume", cut, "--quiet")
    assert r.returncode == 0, r.stderr

    def rows(d):
        with open(d / "sweep.csv") as fh:
            return [{k: v for k, v in x.items() if k != "wall_s"} for x in csv.DictReader(fh)]
    assert rows(whole) == rows(cut) and len(rows(cut)) == 12
    with np.load(whole / sweeps.SWEEP_ROWS) as a, np.load(cut / sweeps.SWEEP_ROWS) as b:
        assert a.files == b.files
        wall = list(a["columns"]).index("wall_s")
        for k in a.files:
            x, y = (np.delete(z[k], wall, axis=1) if k == "values" else z[k] for z in (a, b))
            assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), k
    for name in ("sweep_map.png", "sweep_map.pdf"):               # the map: the same file
        assert _sha(whole / name) == _sha(cut / name), name


def test_the_map_s_cells_come_from_the_plan_not_from_printed_digits():
    from alefsi.figures.sweep_map import _cells
    plan_W, plan_g = list(np.linspace(0.5, 3, 6)), [0.5, 1.0]
    Wo = [float(f"{w:.10g}") if i % 2 else w for i, w in enumerate(plan_W)] * 2   # read back from a CSV
    g = [0.5000000000000001] * 3 + [0.5] * 3 + [1.0] * 6                    # a case's groups
    cells = _cells(np.array(Wo), np.array(g), plan_W, plan_g)
    assert cells is not None and len(set(cells[2])) == 12
    assert _cells(np.array(Wo[:11]), np.array(g[:11]), plan_W, plan_g) is None   # not a full grid


def test_an_older_sweep_folder_is_read_from_its_csv_and_a_row_without_profile_is_redone(tmp_path):
    grid = [(1.0, 1.0), (2.0, 1.0), (3.0, 1.0)]
    head = ",".join(sweeps.COLUMNS)
    def line(w):
        return ",".join([f"{w:g}", "1"] + ["0.5"] * (len(sweeps.NUMERIC_COLUMNS) - 2) + ["ok", ""])
    (tmp_path / "sweep.csv").write_text("\n".join([head, line(1.0), line(2.0), line(3.0)]) + "\n")
    np.savez(tmp_path / "sweep_profiles.npz", Wo=[1.0, 2.0], gamma=[1.0, 1.0], Z=np.linspace(0, 1, 3),
             P1=np.ones((2, 3)))                               # the layout before issue 27: 2 profiles
    done = sweeps.read_rows(tmp_path, grid)
    assert sorted(done) == [0, 1] and done[1]["P1_profile"].shape == (3,)


def test_verdicts_are_counted_apart():
    from alefsi.cli.sweep import verdict_counts
    rows = [{"validity": v} for v in ["ok"] * 3 + ["caution"] * 45 + ["outside"] * 15 + ["failed"]]
    said = verdict_counts(rows)
    assert "15 outside" in said and "45 to be read with caution" in said and "failed" not in said
    assert verdict_counts([{"validity": "ok"}]) == ""


# --------------------------------------------------------------------------- full disks
class _FullDisk:
    """A file that takes `room` bytes, then fails as a full disk does."""

    def __init__(self, fd, room):
        self.fh, self.room = os.fdopen(fd, "wb"), room

    def write(self, data):
        if len(data) > self.room:
            raise OSError(errno.ENOSPC, "No space left on device")
        self.room -= len(data)
        return self.fh.write(data)

    def __getattr__(self, name):
        return getattr(self.fh, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.fh.close()
        return False


def test_a_full_disk_in_an_npz_leaves_no_file_and_no_traceback(tmp_path, monkeypatch, capfd):
    import gc

    import alefsi.output.rundir as rundir
    monkeypatch.setattr(rundir, "_fdopen", lambda fd, mode: _FullDisk(fd, 100))
    target = tmp_path / "checkpoint.npz"
    with pytest.raises(OSError) as exc:
        rundir.write_npz_atomic(target, a=np.random.default_rng(0).random(10000))
    assert exc.value.filename == str(target) and exc.value.errno == errno.ENOSPC
    assert "not written" in exc.value.kept
    gc.collect()                                   # a half-written zip writer would complain here
    _no_traceback(capfd.readouterr().err)
    assert list(tmp_path.iterdir()) == []


def _tmpfs(path: Path, size: str) -> bool:
    if os.geteuid() != 0 or shutil.which("mount") is None:
        return False
    path.mkdir()
    return subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
                          capture_output=True).returncode == 0


@pytest.mark.dolfin
def test_a_full_disk_in_a_sweep_is_one_line_and_leaves_no_half_file(tmp_path):
    pytest.importorskip("dolfin")
    disk = tmp_path / "disk"
    if not _tmpfs(disk, "64k"):
        pytest.skip("needs root to mount a small tmpfs (the full disk)")
    try:
        r = alefsi("sweep", "--Wo", "1,2", "--gamma", "1", "--preset", "tiny", "--quiet", "--out",
                   disk / "s")
        assert r.returncode != 0 and "internal error" not in r.stderr
        _no_traceback(r.stderr + r.stdout)
        line = r.stderr.strip()
        assert line.count("\n") == 0 and "No space left on device" in line, r.stderr
        assert "sweep_map" in line and "2 of 2 cases are kept" in line and "--resume" in line
        names = sorted(p.name for p in (disk / "s").iterdir())
        assert not [n for n in names if n.endswith(".tmp")], names       # no stray temp file
        assert not [n for n in names if n.startswith("sweep_map")], names  # no half of a map
        assert _npz_rows(disk / "s") == 2
        with open(disk / "s" / "sweep.csv") as fh:
            assert len(list(csv.DictReader(fh))) == 2
    finally:
        subprocess.run(["umount", str(disk)])


# --------------------------------------------------------------------------- signals
def _catches_sigterm(pid) -> bool:
    """The process catches SIGTERM (/proc: the mask of caught signals): alefsi.cli.signals.install
    has run, the first thing the command does."""
    try:
        line = next(x for x in Path(f"/proc/{pid}/status").read_text().splitlines()
                    if x.startswith("SigCgt:"))
    except (OSError, StopIteration):
        return False
    return bool(int(line.split()[1], 16) >> (signal.SIGTERM - 1) & 1)


@pytest.mark.dolfin
def test_a_signal_at_any_moment_is_an_exit_code_and_a_resumable_state(tmp_path):
    pytest.importorskip("dolfin")
    run = ["simulate", "--Wo", "2", "--gamma", "1", "--preset", "tiny", "--no-compare", "--quiet"]
    # from the first line of ours on (before it, the interpreter itself starts: its first ~0.05 s),
    # while the rest of the command is still being imported: nothing made, exit 130
    p = subprocess.Popen([*PY, *run, "--out", str(tmp_path / "a")], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=ENV)
    assert _wait_for(lambda: _catches_sigterm(p.pid), timeout=60), "no handler installed"
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130 and "interrupted" in err, err
    _no_traceback(err)
    # SIGTERM (a scheduler's limit) mid-run: exit 143, the checkpoint resumes
    d = tmp_path / "b"
    p = subprocess.Popen([*PY, *run, "--cycles", "4", "--checkpoint-every", "12", "--out", str(d)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    assert _wait_for(lambda: (d / "checkpoint.npz").exists()), p.communicate()
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 143 and "interrupted (SIGTERM)" in err, err
    _no_traceback(err)
    r = alefsi("simulate", "--resume", d, "--quiet")
    assert r.returncode == 0 and (d / "summary.json").exists(), r.stderr
    # in the last moments (the result printed, Python shutting down): no traceback, no death by
    # the signal, and the run is complete
    for extra in (0.0, 0.1):
        d = tmp_path / f"c{extra}"
        p = subprocess.Popen([*PY, *run, "--cycles", "1", "--out", str(d)], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=ENV)
        for line in p.stdout:
            if line.startswith("}"):
                break
        time.sleep(extra)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=120)
        assert p.returncode in (0, 130), (extra, p.returncode, err)
        _no_traceback(err)
        assert json.loads((d / "summary.json").read_text())["steps"] > 0
        assert "nothing to resume" in alefsi("simulate", "--resume", d).stdout


# --------------------------------------------------------------------------- flags
def test_a_flag_given_twice_is_an_error(capsys):
    cases = ((["theory", "streaming", "--Wo", "2", "--Wo", "3", "--gamma", "1"], "--Wo given twice"),
             (["theory", "streaming", "--Wo", "2", "--gamma", "1", "--variant", "paper", "--theory",
               "paper"], "--variant and --theory both given"),
             (["simulate", "--Wo", "2", "--gamma", "1", "--backflow", "--no-backflow", "--out", "x"],
              "--backflow and --no-backflow"),
             (["sweep", "--Wo", "1", "--gamma", "1", "--out", "a", "--out", "b"], "--out given twice"))
    for argv, word in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert word in err and err.count("\n") == 1, err
    # a list flag may repeat
    from alefsi.cli.app import build_parser
    args = build_parser().parse_args(["reproduce", "--emit-jobs", "slurm", "--sbatch-option", "mem=1G",
                                      "--sbatch-option", "qos=x"])
    assert args.sbatch_option == ["mem=1G", "qos=x"]


def test_theory_out_is_honoured_or_refused(tmp_path, capsys):
    f = tmp_path / "q.json"
    assert main(["theory", "streaming", "--Wo", "2", "--gamma", "1", "--json", "--out", str(f)]) == 0
    assert json.loads(f.read_text())["Wo"] == 2.0 and capsys.readouterr().out == ""
    g = tmp_path / "one.csv"
    assert main(["theory", "streaming", "--Wo", "2", "--gamma", "1", "--out", str(g)]) == 0
    assert g.read_text().splitlines()[0].startswith("Wo,gamma") and len(g.read_text().splitlines()) == 2
    h = tmp_path / "p.json"
    assert main(["theory", "primary", "--Wo", "2", "--gamma", "1", "--json", "--out", str(h)]) == 0
    assert "P0a_re" in json.loads(h.read_text())
    capsys.readouterr()
    for argv, word in ((["theory", "streaming", "--Wo", "2", "--gamma", "1", "--overwrite"], "--overwrite"),
                       (["theory", "streaming", "--Wo", "1,2", "--gamma", "1", "--nz", "30"], "--nz")):
        assert main(argv) == 2
        assert word in capsys.readouterr().err


def test_listing_tasks_makes_no_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["reproduce", "--all", "--out", "rel", "--tasks"]) == 0
    assert capsys.readouterr().out.strip().splitlines()[-1].isdigit()
    assert main(["figure", "5", "--out", "rel2", "--dry-run"]) == 0
    assert list(tmp_path.iterdir()) == []


def test_flags_a_mode_ignores_are_refused(tmp_path, capsys):
    out = str(tmp_path / "o")
    r = ["reproduce", "--quick", "--out", out]
    cases = ((r + ["--tasks", "--check"], "--check does nothing with --tasks"),
             (r + ["--task", "0", "--theory", "paper"], "--theory"),
             (r + ["--partition", "p"], "--partition is for --emit-jobs"),
             (r + ["--overwrite"], "--overwrite is for --emit-jobs"),
             (r + ["--emit-jobs", "slurm", "--sbatch-option", "array=1"], "set --array themselves"),
             (r + ["--emit-jobs", "slurm", "--sbatch-option", "mem"], "KEY=VALUE"),
             (["figure", "2", "--out", out, "--preset", "tiny"], "theory-only"))
    for argv, word in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert word in err and err.count("\n") == 1, err
    assert not (tmp_path / "o").exists()                      # refused: no folder left behind


@pytest.mark.dolfin
def test_a_refused_run_leaves_no_folder(tmp_path, capsys):
    pytest.importorskip("dolfin")
    new = tmp_path / "new" / "deeper" / "run"
    for extra in (["--control", "flow", "--newton", "faithful"],      # refused by the library's rules
                  ["--method", "perturbation", "--write-published-layout"],
                  ["--method", "perturbation", "--harmonics", "3"]):
        argv = ["simulate", "--Wo", "2", "--gamma", "1", "--preset", "tiny", "--out", str(new), *extra]
        assert main(argv) == 2, extra
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "--steps-per-cycle" not in err, err
        assert not (tmp_path / "new").exists(), extra
    mine = tmp_path / "mine"                                   # a folder the user made stays
    mine.mkdir()
    assert main(["simulate", "--Wo", "2", "--gamma", "1", "--method", "perturbation",
                 "--write-published-layout", "--out", str(mine)]) == 2
    assert mine.is_dir()


# --------------------------------------------------------------------------- Slurm
FAKE_SRUN = """#!/bin/sh
# srun: its own options dropped, the command run once
while [ $# -gt 0 ]; do
  case "$1" in --mpi=*) shift ;; -n) shift 2 ;; *) break ;; esac
done
exec "$@"
"""
FAKE_SBATCH = """#!/bin/sh
echo "$*" >> "$SBATCH_LOG"
echo "$((1000 + $(wc -l < "$SBATCH_LOG")));cluster"
"""


@pytest.mark.dolfin
def test_the_emitted_scripts_run_on_a_site_where_alefsi_is_not_on_the_path(tmp_path):
    pytest.importorskip("dolfin")
    out = tmp_path / "out"
    r = alefsi("reproduce", "--quick", "--preset", "tiny", "--out", out, "--emit-jobs", "slurm",
               "--partition", "short", "--account", "proj7", "--sbatch-option", "mem=2G",
               "--sbatch-option", "qos=debug")
    assert r.returncode == 0, r.stderr
    jobs = out / "jobs"
    array, figs = (jobs / "reproduce.sbatch").read_text(), (jobs / "figures.sbatch").read_text()
    submit = (jobs / "submit.sh").read_text()
    cmd = next(ln for ln in array.splitlines() if ln.startswith("srun"))
    exe = cmd.split()[4]
    assert cmd.startswith("srun --mpi=pmix -n 1 ") and os.path.isabs(exe) and os.access(exe, os.X_OK)
    for line in ("#SBATCH --partition=short", "#SBATCH --account=proj7", "#SBATCH --mem=2G",
                 "#SBATCH --qos=debug", "#SBATCH --cpus-per-task=1", f"#SBATCH --output={jobs}/%x-%A_%a.out"):
        assert line in array, line
    assert "#SBATCH --time=" in array and f"#SBATCH --output={jobs}/%x-%j.out" in figs
    assert "--cached-only" in figs and "--dependency=afterany:" in submit
    fake = tmp_path / "bin"
    fake.mkdir()
    for name, text in (("srun", FAKE_SRUN), ("sbatch", FAKE_SBATCH)):
        (fake / name).write_text(text)
        (fake / name).chmod(0o755)
    site = {"HOME": os.environ.get("HOME", str(tmp_path)), "PATH": f"{fake}:/usr/bin:/bin",
            "SBATCH_LOG": str(tmp_path / "sbatch.log")}              # no venv, no PYTHONPATH
    def run(script, **extra):
        return subprocess.run(["bash", str(jobs / script)], capture_output=True, text=True,
                              env={**site, **extra}, cwd="/", timeout=600)
    r = run("figures.sbatch")                                    # before the task: listed, refused
    assert r.returncode == 1 and "0 (simulation Wo=2 gamma=1: not computed)" in r.stderr, r.stderr
    assert "sbatch --array=0" in r.stderr
    r = run("reproduce.sbatch", SLURM_ARRAY_TASK_ID="0")
    assert r.returncode == 0, r.stderr[-3000:]
    r = run("figures.sbatch")
    assert r.returncode == 0 and (out / "report.html").exists(), r.stderr[-3000:]
    r = run("submit.sh")
    assert r.returncode == 0, r.stderr
    calls = (tmp_path / "sbatch.log").read_text().splitlines()
    assert calls[0].startswith("--parsable --array=0-0 --time=") and calls[0].endswith("reproduce.sbatch")
    assert calls[1] == "--parsable --dependency=afterany:1001 figures.sbatch"
