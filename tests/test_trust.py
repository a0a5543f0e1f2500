"""Trust outside the paper's corner (issue 21): locked folders (two real processes), nothing
overwritten, sweeps that resume after Ctrl-C, ranges that say what they mean, OS errors that name
their file, the command line's small promises."""
import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from alefsi.cli import main
from alefsi.errors import RunLockedError
from alefsi.output.lock import LOCK, FolderLock, lock_holder
from alefsi.output.rundir import write_bytes_atomic

ENV = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))


def alefsi(*argv, timeout=600):
    return subprocess.run([sys.executable, "-m", "alefsi.cli", *map(str, argv)], capture_output=True,
                          text=True, timeout=timeout, env=ENV)


def _wait_for(pred, timeout=300.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if pred():
            return True
        time.sleep(0.2)
    return False


# --------------------------------------------------------------------------- locks
def test_a_lock_refuses_a_second_holder_and_a_stale_one_is_taken_over(tmp_path):
    d = tmp_path / "run"
    notes = []
    with FolderLock(d, "run folder"):
        assert lock_holder(d)["pid"] == os.getpid()
        with pytest.raises(RunLockedError, match=f"process {os.getpid()}"):
            FolderLock(d).acquire()
    assert not (d / LOCK).exists() and lock_holder(d) is None
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True).stdout.strip()
    info = {"pid": int(dead), "host": os.uname().nodename, "started": "then", "command": "x"}
    (d / LOCK).write_text(json.dumps(info))
    assert lock_holder(d) is None                                 # stale: that pid is gone
    with FolderLock(d, note=notes.append):
        pass
    assert notes and "stale" in notes[0] and dead in notes[0]


@pytest.mark.dolfin
def test_a_running_simulation_refuses_a_second_writer_and_a_resume(tmp_path):
    pytest.importorskip("dolfin")
    d = tmp_path / "run"
    first = subprocess.Popen([sys.executable, "-m", "alefsi.cli", "simulate", "--Wo", "2", "--gamma",
                              "1", "--preset", "tiny", "--cycles", "60", "--checkpoint-every", "12",
                              "--quiet", "--no-compare", "--out", str(d)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=ENV)
    try:
        assert _wait_for(lambda: (d / "checkpoint.npz").exists()), "the first run never checkpointed"
        for argv in (["simulate", "--Wo", "2", "--gamma", "1", "--preset", "tiny", "--out", d,
                      "--overwrite"], ["simulate", "--resume", d]):
            r = alefsi(*argv)
            assert r.returncode == 2 and f"process {first.pid}" in r.stderr, r.stderr
            assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
        first.send_signal(signal.SIGKILL)                         # leaves a stale lock
        first.wait(timeout=60)
        assert (d / LOCK).exists()
        r = alefsi("simulate", "--Wo", "2", "--gamma", "1", "--preset", "tiny", "--cycles", "1",
                   "--quiet", "--no-compare", "--overwrite", "--out", d)
        assert r.returncode == 0 and "took over the stale lock" in r.stderr, r.stderr
        assert not (d / LOCK).exists() and (d / "summary.json").exists()
    finally:
        if first.poll() is None:
            first.kill()


# --------------------------------------------------------------------------- sweeps
@pytest.mark.dolfin
def test_a_sweep_interrupted_by_ctrl_c_keeps_its_rows_and_resumes(tmp_path):
    pytest.importorskip("dolfin")
    d = tmp_path / "sweep"
    grid = ["--Wo", "0.5:3:120", "--gamma", "1", "--preset", "tiny"]
    p = subprocess.Popen([sys.executable, "-m", "alefsi.cli", "sweep", *grid, "--quiet", "--out", str(d)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    rows = lambda: max(0, len((d / "sweep.csv").read_text().splitlines()) - 1) \
        if (d / "sweep.csv").exists() else 0                     # noqa: E731
    assert _wait_for(lambda: rows() >= 2), p.communicate()
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    done = rows()
    assert p.returncode == 130 and f"--resume {d}" in err and f"{done} of 120 cases" in err, err
    assert 2 <= done < 120 and not (d / "sweep_map.png").exists()
    before = (d / "sweep.csv").read_text().splitlines()
    r = alefsi("sweep", "--out", d, *grid)                          # not without --resume
    assert r.returncode == 2 and "--resume" in r.stderr and "--overwrite" in r.stderr
    r = alefsi("sweep", "--resume", d, "--quiet")
    assert r.returncode == 0, r.stderr
    after = (d / "sweep.csv").read_text().splitlines()
    assert len(after) == 121 and after[:len(before)] == before     # the first rows were kept, not redone
    with np.load(d / "sweep_profiles.npz") as z:
        assert z["P1"].shape[0] == 120
    assert (d / "sweep_map.png").exists() and not (d / LOCK).exists()


def test_theory_out_is_not_overwritten_without_the_flag(tmp_path, capsys):
    f = tmp_path / "q.csv"
    f.write_text("mine\n")
    argv = ["theory", "streaming", "--Wo", "1,2", "--gamma", "1", "--out", str(f)]
    assert main(argv) == 2 and "--overwrite" in capsys.readouterr().err
    assert f.read_text() == "mine\n"
    assert main(argv + ["--overwrite"]) == 0 and f.read_text().startswith("Wo,gamma")


@pytest.mark.parametrize("text,word", [("0.5:0.5:4", "0.5:4:8"), ("1,1,2", "repeated"),
                                       ("1:2", "start:stop:count")])
def test_ranges_say_what_they_mean(text, word, capsys):
    assert main(["theory", "streaming", "--Wo", text, "--gamma", "1"]) == 2
    err = capsys.readouterr().err
    assert word in err and err.count("\n") == 1


# --------------------------------------------------------------------------- small promises
def test_no_prefix_matching_no_empty_out_and_home_is_expanded(tmp_path, capsys, monkeypatch):
    assert main(["theory", "streaming", "--Wo", "2", "--gam", "1"]) == 2
    assert "--gam" in capsys.readouterr().err
    assert main(["theory", "streaming", "--Wo", "1,2", "--gamma", "1", "--out", ""]) == 2
    assert "--out is empty" in capsys.readouterr().err
    monkeypatch.setenv("HOME", str(tmp_path))
    assert main(["theory", "streaming", "--Wo", "1,2", "--gamma", "1", "--out", "~/q.csv"]) == 0
    assert (tmp_path / "q.csv").exists() and not Path("~").exists()


def test_a_full_disk_names_the_file_and_leaves_nothing(tmp_path):
    target = tmp_path / "out.bin"

    def full(fh):
        raise OSError(errno.ENOSPC, "No space left on device")
    with pytest.raises(OSError) as exc:
        from alefsi.output.rundir import write_atomic
        write_atomic(target, full)
    assert exc.value.filename == str(target) and exc.value.errno == errno.ENOSPC
    assert list(tmp_path.iterdir()) == []                         # no half-written temp file
    write_bytes_atomic(target, b"ok")
    assert target.read_bytes() == b"ok"


def test_a_full_disk_through_the_command_is_one_line(tmp_path, monkeypatch, capsys):
    import alefsi.output.rundir as rundir

    def full(path, data):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))
    monkeypatch.setattr("alefsi.cli.theory.write_bytes_atomic", full)
    code = main(["theory", "streaming", "--Wo", "1,2", "--gamma", "1", "--out", str(tmp_path / "q.csv")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "q.csv" in err and "No space left" in err
    assert rundir is not None
