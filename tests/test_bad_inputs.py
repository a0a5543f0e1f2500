"""A user's mistakes (issue 13, items 1 and 2): a representative subset of bench/bad_inputs.py's
cases -- every subcommand, files and folders, physics ranges, ignored flags, corrupt inputs, runs
that must not be overwritten -- each gives one line naming the flag or the file, no traceback and
the right exit code.  Most run in-process (fast); a few through the real `alefsi` command.
The whole list and its messages: docs/bad-inputs.md (bench/bad_inputs.py)."""
import importlib.util
import sys
from pathlib import Path

import pytest

from alefsi.cli import main

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("bad_inputs", ROOT / "bench" / "bad_inputs.py")
bad = importlib.util.module_from_spec(_spec)
sys.modules["bad_inputs"] = bad                    # dataclasses look their module up there
_spec.loader.exec_module(bad)
CASES = {c.id: c for c in bad.CASES}

# (id, a word the message must contain: the flag or the file it is about)
SUBSET = [
    ("g2", "bogus"), ("t2", "--Wo"), ("t4", "--Wo"), ("t6", "a:b"), ("t13", "--theta"),
    ("t19", "--out"), ("t20", "--out"), ("t21", "a_file.txt"), ("t26", "--eps"), ("t30", "--b0"),
    ("t31", "--G"), ("t33", "--l"), ("t37", "--paper"),
    ("s3", "--Wo"), ("s10", "--beta"), ("s12", "--eps"), ("s13", "--eps"), ("s15", "--nu"),
    ("n1", "--preset"), ("n2", "--stations"), ("n4", "--nz"), ("n11", "--inner-rtol"),
    ("n13", "--xdmf-phases"), ("n18", "--resolution"), ("n19", "--lu-method"), ("n21", "--grade-z"),
    ("p1", "--rho-f"), ("p3", "--Wo"), ("p4", "--h0"), ("p8", "--nu"), ("p9", "--solid-form"),
    ("o1", "--out"), ("o2", "--out"), ("o4", "--overwrite"), ("o5", "--resume"),
    ("r1", "--resume"), ("r4", "run.json"), ("r5", "run.json"), ("r6", "--Wo"), ("r8", "--overwrite"),
    ("f1", "figure"), ("f3", "--out"), ("f6", "--cache"), ("f8", "--jobs"), ("f12", "--check"),
    ("f14", "--jobs"), ("sw1", "--Wo"), ("sw4", "--jobs"), ("sw5", "--jobs"), ("sw7", "--out"),
    ("c1", "does not exist"), ("c2", "notzip.zip"), ("c3", "other.zip"), ("c4", "checksum"),
    ("c5", "--case"), ("c9", "pmean000160.csv"), ("c10", "pmean000170.csv"),
    ("c11", "dispdata000165.csv"), ("c12", "pmean000161.csv"), ("c13", "pmean000162.csv"),
    ("c15", "qin000170.csv"), ("c17", "z looks scaled"), ("c18", "--resume"),
    ("c19", "summary.json"), ("c21", "--against"), ("c23", "--plot"), ("c25", "--steps-per-cycle"),
    ("a4", "--out"), ("a5", "--out"), ("a6", "--overwrite"), ("a7", "summary.json"),
    # issue 21
    ("u1", "start:stop:count"), ("u2", "repeated"), ("u3", "--gam"), ("u4", "--out is empty"),
    ("u5", "--overwrite"), ("u6", "--resume"), ("u7", "sweep.json"), ("u8", "--Wo"),
    ("u9", "being written by process"), ("u10", "being written by process"),
    ("u11", "being written by process"), ("u12", "beta"), ("u15", "--Wo"),
    # issues 19, 20
    ("h1", "--harmonics"), ("h2", "--init"), ("h3", "--method"),
    ("h6", "--stab-steps-per-cycle"), ("h7", "--hb-max-time"),
    ("h8", "--hb-init-state"), ("h9", "a_file.txt"), ("m1", "mpiexec"), ("m3", "--task"), ("m4", "--task"),
    ("m6", "--ranks-per-task"), ("m7", "--emit-jobs"),
    # issue 27
    ("d1", "--Wo given twice"), ("d2", "--no-backflow"), ("d3", "--theory"), ("d4", "--overwrite"),
    ("d5", "--overwrite"), ("d6", "--nz"), ("d7", "--cycles"), ("d8", "--harmonics"),
    ("d10", "--write-published-layout"), ("d12", "--check"), ("d13", "--theory"), ("d14", "--partition"),
    ("d15", "--array"), ("d16", "KEY=VALUE"), ("d17", "--srun-mpi"), ("d18", "--sbatch-template"),
    ("d19", "--overwrite"), ("d21", "25 of 96"), ("d22", "incomplete data"), ("f7", "theory-only"),
    # issue 25
    ("q1", "--q0"), ("q2", "--q0"), ("q3", "--q0"), ("q4", "--p0"), ("q5", "--omega"), ("q6", "--Wo"),
]
THROUGH_THE_COMMAND = ["g1", "n4", "o4", "c9", "a4", "u10", "u12"]


@pytest.fixture(scope="module")
def fx(tmp_path_factory):
    return bad.make_fixtures(tmp_path_factory.mktemp("bad"))


def _run_in_process(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:                   # argparse: parser.exit(2, one line)
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("cid,word", SUBSET, ids=[c for c, _ in SUBSET])
def test_bad_input_gives_one_line_and_the_right_exit_code(fx, capsys, cid, word):
    case = CASES[cid]
    snapshot = {p: p.read_bytes() for p in Path(fx["finished"]).iterdir()} if cid == "o4" else None
    code, out, err = _run_in_process(bad.argv_of(case, fx), capsys)
    assert code == case.expect, (cid, err)
    assert "Traceback" not in err + out
    lines = [ln for ln in err.splitlines() if ln.strip() and "warning:" not in ln]
    assert len(lines) == 1 and lines[0].startswith("alefsi"), (cid, err)
    assert word in lines[0], (cid, lines[0])
    if case.nothing:                               # a refused run leaves no folder behind
        assert not bad.new_path(case, fx).exists(), cid
    if snapshot is not None:                       # nothing a user made is touched
        assert {p: p.read_bytes() for p in Path(fx["finished"]).iterdir()} == snapshot


def test_a_resumable_checkpoint_is_kept(fx, capsys):
    ck = Path(fx["killed"]) / "checkpoint.npz"
    before = ck.read_bytes()
    code, _, err = _run_in_process(bad.argv_of(CASES["o5"], fx), capsys)
    assert code == 2 and "at step 12" in err and f"--resume {fx['killed']}" in err
    assert ck.read_bytes() == before


@pytest.mark.parametrize("cid", THROUGH_THE_COMMAND)
def test_through_the_real_command(fx, cid):
    r = bad.run_case(CASES[cid], fx)
    assert r["ok"] and not r["traceback"] and r["code"] == CASES[cid].expect, r


def test_the_bench_covers_every_subcommand_and_about_a_hundred_inputs():
    cmds = {c.argv[0] if c.argv else "" for c in bad.CASES}
    assert {"theory", "simulate", "figure", "reproduce", "compare", "archive"} <= cmds
    assert len(bad.CASES) >= 100
    assert len({c.id for c in bad.CASES}) == len(bad.CASES)
