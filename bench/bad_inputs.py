"""Bad inputs: about a hundred mistakes a user can make with `alefsi`, each run as a command, with the
exit code and the message recorded into docs/bad-inputs.md.

    .venv/bin/python bench/bad_inputs.py [--out docs/bad-inputs.md] [--fast] [--only ID,ID]

--fast skips the cases that start a (tiny) simulation.  Every case says which exit code it expects:
2 a bad input, 1 a run that failed, 0 accepted (with a warning).  A case fails when its exit code
differs, when it prints a Python traceback, or when an error is not exactly one line on stderr.
tests/test_bad_inputs.py runs a representative subset of CASES.  Fixtures (run folders, published-
layout folders, bundles, read-only folders) are made in a temporary folder by `make_fixtures`.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

# bench/theory.py is named like the package: keep this folder off the import path
sys.path[:] = [p for p in sys.path if os.path.abspath(p or ".") != os.path.dirname(os.path.abspath(__file__))]

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ALEFSI = str(Path(sys.executable).parent / "alefsi")


@dataclass(frozen=True)
class Bad:
    id: str
    argv: tuple            # with {fixture} placeholders (make_fixtures), {new} = a fresh path
    expect: int            # 2 bad input, 1 failed run, 0 accepted with a warning
    what: str
    slow: bool = False     # starts a (tiny) simulation
    nothing: bool = False  # must leave no {new} behind (a refused run makes no folder)
    root: bool = False     # needs root (a small tmpfs: a full disk); left out otherwise


def _b(id, argv, expect, what, slow=False, nothing=False, root=False):
    return Bad(id, tuple(argv.split()), expect, what, slow, nothing, root)


TINY = "--preset tiny --cycles 1 --no-compare"
CASES = [
    # ------------------------------------------------------------------ the command itself
    _b("g1", "", 2, "no command"),
    _b("g2", "bogus", 2, "unknown command"),
    _b("g3", "--bogus", 2, "unknown option"),
    _b("g4", "theory", 2, "theory without a subcommand"),
    # ------------------------------------------------------------------ theory
    _b("t1", "theory streaming --gamma 1", 2, "--Wo missing"),
    _b("t2", "theory streaming --Wo -1 --gamma 1", 2, "negative Wo"),
    _b("t3", "theory streaming --Wo 0 --gamma 1", 2, "Wo = 0"),
    _b("t4", "theory streaming --Wo nan --gamma 1", 2, "Wo = NaN"),
    _b("t5", "theory streaming --Wo inf --gamma 1", 2, "Wo = inf"),
    _b("t6", "theory streaming --Wo a:b --gamma 1", 2, "malformed range"),
    _b("t7", "theory streaming --Wo 1:2:0 --gamma 1", 2, "range of 0 points"),
    _b("t8", "theory streaming --Wo 1,x --gamma 1", 2, "malformed list"),
    _b("t9", "theory streaming --Wo 1:2:3 --gamma 1 --json", 2, "--json with a sweep"),
    _b("t10", "theory streaming --Wo 2 --gamma -1", 2, "negative gamma"),
    _b("t11", "theory streaming --Wo 2 --gamma 0", 2, "gamma = 0"),
    _b("t12", "theory streaming --Wo 2 --gamma 1 --nz 1", 2, "one output station"),
    _b("t13", "theory streaming --Wo 2 --gamma 1 --theta -1", 2, "negative theta"),
    _b("t14", "theory streaming --Wo 2 --gamma 1 --vartheta nan", 2, "vartheta NaN"),
    _b("t15", "theory streaming --Wo 2 --gamma 1 --tension -1", 2, "negative tension"),
    _b("t16", "theory streaming --Wo 2 --gamma 1 --method foo", 2, "unknown method"),
    _b("t17", "theory streaming --Wo 2 --gamma 1 --control volume", 2, "unknown control"),
    _b("t18", "theory streaming --Wo 0.5:5:10 --gamma 1 --out {new}/q.csv", 0,
       "--out into a missing folder (made)"),
    _b("t19", "theory streaming --Wo 0.5:5:10 --gamma 1 --out {dir}", 2, "--out is a folder"),
    _b("t20", "theory streaming --Wo 0.5:5:10 --gamma 1 --out {ro}/q.csv", 2,
       "--out in a read-only folder"),
    _b("t21", "theory streaming --Wo 0.5:5:10 --gamma 1 --out {file}/q.csv", 2,
       "--out below a file"),
    _b("t22", "theory streaming --Wo 1e9 --gamma 1", 0, "Wo = 1e9 (warning: eps_f Wo^2)"),
    _b("t23", "theory streaming --Wo 2 --gamma 1e12", 0, "gamma = 1e12 (warning: stations)"),
    _b("t24", "theory streaming --Wo 0.1:10:50 --gamma 0.25,1", 0, "sweep into the theory's edge"),
    _b("t25", "theory primary --Wo 1:2:3 --gamma 1", 2, "primary with a sweep"),
    _b("t26", "theory primary --Wo 2 --gamma 1 --eps 0", 2, "--eps 0"),
    _b("t27", "theory primary --Wo 2 --gamma 1 --eps 1.5", 2, "--eps > 1"),
    _b("t28", "theory primary --Wo 2 --gamma 1 --nu 0.5", 2, "nu = 0.5"),
    _b("t29", "theory params", 2, "params without a device"),
    _b("t30", "theory params --h0 1e-5", 2, "params, most flags missing"),
    _b("t31", "theory params --h0 1e-5 --b0 1e-5 --l 1e-3 --E 1e6 --G 1e5 --nu 0.45 --rho-f 1000 "
              "--mu-f 1e-3 --omega 100 --p0 100", 2, "both --E and --G"),
    _b("t32", "theory params --h0 -1e-5 --b0 1e-5 --l 1e-3 --E 1e6 --nu 0.45 --rho-f 1000 --mu-f 1e-3 "
              "--omega 100 --p0 100", 2, "negative --h0"),
    _b("t33", "theory params --h0 2e-3 --b0 1e-5 --l 1e-3 --E 1e6 --nu 0.45 --rho-f 1000 --mu-f 1e-3 "
              "--omega 100 --p0 100", 2, "--h0 longer than --l"),
    _b("t34", "theory params --h0 1e-5 --b0 1e-5 --l 1e-3 --E 1e6 --nu 0.7 --rho-f 1000 --mu-f 1e-3 "
              "--omega 100 --p0 100", 2, "nu = 0.7"),
    _b("t35", "theory params --h0 1e-5 --b0 1e-5 --l 1e-3 --E 1e6 --nu 0.45 --rho-f 1000 --mu-f 1e-3 "
              "--omega 100 --p0 100 --q0 1e-6", 2, "both --p0 and --q0"),
    _b("t36", "theory params --paper 2 -1", 2, "--paper with a negative gamma"),
    _b("t37", "theory params --paper 2 1 --h0 1e-5", 2, "--paper with a dimensional flag"),
    _b("t38", "theory params --h0 abc", 2, "--h0 not a number"),
    # ------------------------------------------------------------------ simulate: the case
    _b("s1", "simulate", 2, "nothing given"),
    _b("s2", "simulate --Wo 2 --gamma 1", 2, "--out missing"),
    _b("s3", "simulate --gamma 1 --out {new}", 2, "--Wo missing"),
    _b("s4", "simulate --Wo -1 --gamma 1 --out {new}", 2, "negative --Wo"),
    _b("s5", "simulate --Wo 0 --gamma 1 --out {new}", 2, "--Wo 0"),
    _b("s6", "simulate --Wo nan --gamma 1 --out {new}", 2, "--Wo NaN"),
    _b("s7", "simulate --Wo 2 --gamma 0 --out {new}", 2, "--gamma 0"),
    _b("s8", "simulate --Wo 2 --gamma inf --out {new}", 2, "--gamma inf"),
    _b("s9", "simulate --Wo 2 --gamma 1 --beta 0 --out {new}", 2, "--beta 0"),
    _b("s10", "simulate --Wo 2 --gamma 1 --beta 1.5 --out {new}", 2, "--beta 1.5"),
    _b("s11", "simulate --Wo 2 --gamma 1 --beta -0.1 --out {new}", 2, "negative --beta"),
    _b("s12", "simulate --Wo 2 --gamma 1 --eps 0 --out {new}", 2, "--eps 0 (was ZeroDivisionError)"),
    _b("s13", "simulate --Wo 2 --gamma 1 --eps -0.1 --out {new}", 2, "negative --eps"),
    _b("s14", "simulate --Wo 2 --gamma 1 --eps 1 --out {new}", 2, "--eps 1"),
    _b("s15", "simulate --Wo 2 --gamma 1 --nu 0.5 --out {new}", 2, "--nu 0.5"),
    _b("s16", "simulate --Wo 2 --gamma 1 --nu -0.1 --out {new}", 2, "negative --nu"),
    _b("s17", "simulate --Wo x --gamma 1 --out {new}", 2, "--Wo not a number"),
    # ------------------------------------------------------------------ simulate: numerics
    _b("n1", "simulate --Wo 2 --gamma 1 --preset bogus --out {new}", 2, "unknown preset"),
    _b("n2", "simulate --Wo 2 --gamma 1 --stations 1 --out {new}", 2, "one station"),
    _b("n3", "simulate --Wo 2 --gamma 1 --nz 1 --out {new}", 2, "--nz 1"),
    _b("n4", "simulate --Wo 2 --gamma 1 --nz 3.5 --out {new}", 2, "--nz not an integer"),
    _b("n5", "simulate --Wo 2 --gamma 1 --ny-fluid 0 --out {new}", 2, "no fluid rows"),
    _b("n6", "simulate --Wo 2 --gamma 1 --steps-per-cycle 2 --out {new}", 2, "2 steps per cycle"),
    _b("n7", "simulate --Wo 2 --gamma 1 --cycles 0 --out {new}", 2, "0 cycles"),
    _b("n8", "simulate --Wo 2 --gamma 1 --stop-tol -1 --out {new}", 2, "negative --stop-tol"),
    _b("n9", "simulate --Wo 2 --gamma 1 --grade-z 1 --out {new}", 2, "--grade-z 1"),
    _b("n10", "simulate --Wo 2 --gamma 1 --grade-y -0.5 --out {new}", 2, "negative --grade-y"),
    _b("n11", "simulate --Wo 2 --gamma 1 --inner-rtol 1.5 --out {new}", 2, "--inner-rtol > 1"),
    _b("n12", "simulate --Wo 2 --gamma 1 --xdmf-phases 7 --out {new}", 2, "phase beyond 2 pi"),
    _b("n13", "simulate --Wo 2 --gamma 1 --xdmf-phases a,b --out {new}", 2, "phases not numbers"),
    _b("n14", "simulate --Wo 2 --gamma 1 --checkpoint-every -1 --out {new}", 2,
       "negative --checkpoint-every"),
    _b("n15", "simulate --Wo 2 --gamma 1 --max-retries -1 --out {new}", 2, "negative --max-retries"),
    _b("n16", "simulate --Wo 2 --gamma 1 --mesh gmsh --out {new}", 2, "unknown mesh"),
    _b("n17", "simulate --Wo 2 --gamma 1 --scheme rk4 --out {new}", 2, "unknown scheme"),
    _b("n18", "simulate --Wo 2 --gamma 1 --mesh structured --resolution 50 --out {new}", 2,
       "--resolution with a structured mesh"),
    _b("n19", "simulate --Wo 2 --gamma 1 --newton faithful --lu-method umfpack --out {new}", 2,
       "--lu-method with the faithful Newton"),
    _b("n20", "simulate --Wo 2 --gamma 1 --mesh mshr --nz 100 --out {new}", 2, "--nz with mshr"),
    _b("n21", "simulate --Wo 2 --gamma 1 --resolution 50 --grade-z 0.5 --out {new}", 2,
       "--grade-z with mshr (implied by --resolution)"),
    _b("n22", "simulate --Wo 2 --gamma 1 --preset paper --ny-fluid 4 --out {new}", 2,
       "--ny-fluid with the paper preset's mshr mesh"),
    _b("n23", "simulate --Wo 2 --gamma 1 --progress-every -1 --out {new}", 2,
       "negative --progress-every"),
    # ------------------------------------------------------------------ simulate: physical units
    _b("p1", "simulate --h0 45e-6 --out {new}", 2, "one dimensional flag"),
    _b("p2", "simulate --h0 45e-6 --b0 45e-6 --l 1.45e-3 --E 5.9e5 --G 2e5 --nu 0.45 --rho-f 13204 "
             "--mu-f 0.12 --omega 17951.94 --p0 7584.3 --out {new}", 2, "both --E and --G"),
    _b("p3", "simulate --Wo 2 --h0 45e-6 --b0 45e-6 --l 1.45e-3 --E 5.9e5 --nu 0.45 --rho-f 13204 "
             "--mu-f 0.12 --omega 17951.94 --p0 7584.3 --out {new}", 2, "groups and physical units"),
    _b("p4", "simulate --h0 2e-3 --b0 45e-6 --l 1.45e-3 --E 5.9e5 --nu 0.45 --rho-f 13204 "
             "--mu-f 0.12 --omega 17951.94 --p0 7584.3 --out {new}", 2, "--h0 longer than --l"),
    _b("p5", "simulate --h0 45e-6 --b0 45e-6 --l 1.45e-3 --E 5.9e5 --nu 0.45 --rho-f 13204 "
             "--mu-f 0.12 --omega 17951.94 --p0 -1 --out {new}", 2, "negative --p0"),
    _b("p6", "simulate --h0 45e-6 --b0 45e-6 --l 1.45e-3 --E 5.9e5 --nu 0.45 --rho-f 13204 "
             "--mu-f 0.12 --omega 17951.94 --p0 7584.3 --rho-s 0 --out {new}", 2, "--rho-s 0"),
    _b("p7", "simulate --rho-s 1000 --Wo 2 --gamma 1 --out {new}", 2,
       "--rho-s with the groups (a dimensional flag alone)"),
    # issue 25: the incompressible layer
    _b("p8", "simulate --h0 45e-6 --b0 45e-6 --l 1.45e-3 --E 5.9e5 --nu 0.51 --rho-f 13204 "
             "--mu-f 0.12 --omega 17951.94 --p0 7584.3 --out {new}", 2, "--nu 0.51 (a device)"),
    _b("p9", "simulate --h0 45e-6 --b0 45e-6 --l 1.45e-3 --E 5.9e5 --nu 0.5 --rho-f 13204 "
             "--mu-f 0.12 --omega 17951.94 --p0 7584.3 --solid-form displacement --out {new}", 2,
       "nu = 0.5 with the displacement-only solid"),
    _b("p10", "simulate --Wo 2 --gamma 1 --solid-form incompressible --out {new}", 2,
       "unknown --solid-form"),
    _b("p11", "theory streaming --h0 45e-6 --b0 45e-6 --l 1.45e-3 --E 5.9e5 --nu 0.5 --rho-f 13204 "
              "--mu-f 0.12 --omega 17951.94 --p0 7584.3", 2, "the theory of a device at nu = 0.5"),
    # ------------------------------------------------------------------ simulate: folders, runs
    _b("o1", "simulate --Wo 2 --gamma 1 --out {file}", 2, "--out is a file"),
    _b("o2", "simulate --Wo 2 --gamma 1 --out {ro}/run", 2, "--out in a read-only folder"),
    _b("o3", "simulate --Wo 2 --gamma 1 --out {file}/run", 2, "--out below a file"),
    _b("o4", "simulate --Wo 2 --gamma 1 --out {finished}", 2, "a finished run in --out"),
    _b("o5", "simulate --Wo 2 --gamma 1 --out {killed}", 2, "a resumable checkpoint in --out"),
    _b("o6", f"simulate --Wo 2 --gamma 1 {TINY} --out {{logdir}}", 2,
       "--out whose run.log is a folder", slow=True),
    _b("r1", "simulate --resume {missing_dir}", 2, "--resume a missing folder"),
    _b("r2", "simulate --resume {file}", 2, "--resume a file"),
    _b("r3", "simulate --resume {dir}", 2, "--resume a folder without run.json"),
    _b("r4", "simulate --resume {runjson_trunc}", 2, "--resume, truncated run.json"),
    _b("r5", "simulate --resume {runjson_edited}", 2, "--resume, run.json edited by hand"),
    _b("r6", "simulate --resume {killed} --Wo 2", 2, "--resume with case flags"),
    _b("r7", "simulate --resume {killed} --preset quick", 2, "--resume with --preset"),
    _b("r8", "simulate --resume {killed} --overwrite", 2, "--resume with --overwrite"),
    _b("r9", "simulate --resume {finished}", 0, "--resume a finished run (nothing to do)"),
    _b("r10", "simulate --resume {killed_damaged}", 2, "--resume, damaged checkpoint", slow=True),
    _b("r11", "simulate --resume {runjson_only}", 2, "--resume a run killed before its first "
                                                    "checkpoint", slow=True),
    _b("w1", f"simulate --Wo 2 --gamma 1 --beta 0.2 {TINY} --quiet --out {{new}}", 0,
       "--beta 0.2 (warning: O(beta) theory)", slow=True),
    _b("w2", f"simulate --Wo 2 --gamma 1 --beta 0.9 {TINY} --out {{new}}", 0,
       "--beta 0.9 on the tiny mesh: computes, with the warnings of a run beyond the O(beta) theory",
       slow=True),
    _b("w3", f"simulate --Wo 1e9 --gamma 1 {TINY} --quiet --out {{new}}", 0,
       "--Wo 1e9 (warnings: the theory's range, the Stokes layer, the axial mesh)", slow=True),
    _b("w4", f"simulate --Wo 2 --gamma 1e12 {TINY} --quiet --out {{new}}", 0,
       "--gamma 1e12 (warnings: the mesh cannot resolve the pressure)", slow=True),
    # ------------------------------------------------------------------ figure / reproduce
    _b("f1", "figure 99", 2, "unknown figure"),
    _b("f2", "figure x", 2, "figure not a number"),
    _b("f3", "figure 3 --out {file}", 2, "--out is a file"),
    _b("f4", "figure 3 --out {ro}/figs", 2, "--out in a read-only folder"),
    _b("f5", "figure 5 --preset bogus --out {new}", 2, "unknown preset"),
    _b("f6", "figure 5 --cache {file} --out {new}", 2, "--cache is a file"),
    _b("f7", "figure 2 --preset quick --out {new}", 2, "a theory figure with --preset (it does nothing)",
       nothing=True),
    _b("f8", "reproduce --jobs 0 --out {new}", 2, "--jobs 0"),
    _b("f9", "reproduce --all --quick --out {new}", 2, "--all and --quick"),
    _b("f10", "reproduce --preset bogus --out {new}", 2, "unknown preset"),
    _b("f11", "reproduce --quick --out {file}", 2, "--out is a file"),
    _b("f12", "reproduce --quick --check --preset tiny --out {new}", 2,
       "--check with a preset without justified bounds"),
    _b("f13", "reproduce --quick --out {badcache}", 2, "a damaged run in the cache"),
    _b("f14", "figure 5 --jobs 0 --out {new}", 2, "figure --jobs 0"),
    # ------------------------------------------------------------------ sweep
    _b("sw1", "sweep --Wo a --gamma 1 --out {new}", 2, "--Wo not a number"),
    _b("sw2", "sweep --Wo 1 --gamma -1 --out {new}", 2, "a negative --gamma"),
    _b("sw3", "sweep --Wo 1 --gamma 1 --beta 1.5 --out {new}", 2, "--beta outside (0, 1)"),
    _b("sw4", "sweep --Wo 1 --gamma 1,2 --jobs 0 --out {new}", 2, "--jobs 0"),
    _b("sw5", "sweep --Wo 1 --gamma 1,2 --method time --jobs 2 --out {new}", 2,
       "--jobs with the time method"),
    _b("sw6", "sweep --Wo 1 --gamma 1 --method time --control flow --preset paper --out {new}", 2,
       "--control flow with the paper preset's Dirichlet inlet pressure"),
    _b("sw7", "sweep --Wo 1 --gamma 1 --out {file}", 2, "--out is a file"),
    _b("sw8", "sweep --Wo 1 --gamma 1 --preset bogus --out {new}", 2, "unknown preset"),
    # ------------------------------------------------------------------ compare
    _b("c1", "compare {missing_dir}", 2, "a missing archive"),
    _b("c2", "compare {notzip}", 2, "a file that is not a zip"),
    _b("c3", "compare {zip_notbundle}", 2, "a zip that is not a bundle"),
    _b("c4", "compare {tampered}", 2, "a tampered bundle"),
    _b("c5", "compare {published}", 2, "a published-layout folder without a case"),
    _b("c6", "compare {published} --case 2 -1", 2, "--case with a negative gamma"),
    _b("c7", "compare {published} --case 2 1", 2, "default 350 steps per cycle, 41 files"),
    _b("c8", "compare {published} --case 2 1 --steps-per-cycle 0", 2, "--steps-per-cycle 0"),
    _b("c9", "compare {pub_nan} --case 2 1 --steps-per-cycle 40", 2, "NaN in a first data row"),
    _b("c10", "compare {pub_inf} --case 2 1 --steps-per-cycle 40", 2, "inf in a file"),
    _b("c11", "compare {pub_text} --case 2 1 --steps-per-cycle 40", 2, "text in a file"),
    _b("c12", "compare {pub_cols} --case 2 1 --steps-per-cycle 40", 2, "wrong number of columns"),
    _b("c13", "compare {pub_rows} --case 2 1 --steps-per-cycle 40", 2, "one file shorter"),
    _b("c14", "compare {pub_empty} --case 2 1 --steps-per-cycle 40", 2, "an empty file"),
    _b("c15", "compare {pub_gap} --case 2 1 --steps-per-cycle 40", 2, "a qin file missing"),
    _b("c16", "compare {pub_short} --case 2 1 --steps-per-cycle 40", 2, "3 files only"),
    _b("c17", "compare {pub_zscaled} --case 2 1 --steps-per-cycle 40", 2, "z scaled, not metres"),
    _b("c18", "compare {killed}", 2, "a killed run folder"),
    _b("c19", "compare {trunc_summary}", 2, "a truncated summary.json"),
    _b("c20", "compare {empty_summary}", 2, "a summary.json without arrays"),
    _b("c21", "compare {finished} --against {missing_dir}", 2, "a missing --against"),
    _b("c22", "compare {finished} --against {notzip}", 2, "--against not a bundle"),
    _b("c23", "compare {finished} --plot {file}/c.png", 2, "--plot below a file"),
    _b("c24", "compare {finished} --plot {ro}/c.png", 2, "--plot in a read-only folder"),
    _b("c25", "compare {finished} --steps-per-cycle 40", 2, "--steps-per-cycle for a run folder"),
    _b("c26", "compare {published} --case 2 1 --h0 1e-5 --steps-per-cycle 40", 2,
       "--case and dimensional flags"),
    _b("c27", "compare {dir}", 2, "an empty folder"),
    _b("c28", "compare {published} --h0 45e-6 --steps-per-cycle 40", 2,
       "an incomplete device"),
    # ------------------------------------------------------------------ archive
    _b("a1", "archive {missing_dir}", 2, "a missing run folder"),
    _b("a2", "archive {dir}", 2, "a folder without summary.json"),
    _b("a3", "archive {killed}", 2, "a killed run"),
    _b("a4", "archive {finished} --out {dir}", 2, "--out an existing folder"),
    _b("a5", "archive {finished} --out {ro}/b.zip", 2, "--out in a read-only folder"),
    _b("a6", "archive {finished} --out {bundle}", 2, "--out an existing bundle"),
    _b("a7", "archive {trunc_summary}", 2, "a truncated summary.json"),
    _b("a8", "archive {empty_summary}", 2, "summary.json without arrays"),
    _b("a9", "archive {file}", 2, "a file instead of a run folder"),
    # ------------------------------------------------------------------ issue 21: trust
    _b("u1", "sweep --Wo 0.5:0.5:4 --gamma 1 --out {new}", 2, "MATLAB's start:step:stop range"),
    _b("u2", "theory streaming --Wo 1,1,2 --gamma 1", 2, "a list with a repeated value"),
    _b("u3", "simulate --Wo 2 --gam 1 --out {new}", 2, "an abbreviated flag (no prefix matching)"),
    Bad("u4", ("simulate", "--Wo", "2", "--gamma", "1", "--out", ""), 2, "--out ''"),
    _b("u5", "theory streaming --Wo 1,2 --gamma 1 --out {file}", 2, "theory --out an existing file"),
    _b("u6", "sweep --Wo 1 --gamma 1 --out {sweep_done}", 2, "sweep --out a folder with a sweep"),
    _b("u7", "sweep --resume {dir}", 2, "sweep --resume a folder without sweep.json"),
    _b("u8", "sweep --resume {sweep_done} --Wo 1", 2, "sweep --resume with grid flags"),
    _b("u9", "simulate --Wo 2 --gamma 1 --overwrite --out {locked}", 2,
       "a run folder another live process writes"),
    _b("u10", "simulate --resume {locked}", 2, "--resume a run that is still running"),
    _b("u11", "sweep --Wo 1 --gamma 1 --overwrite --out {locked}", 2, "a locked sweep folder"),
    _b("u12", "simulate --method perturbation --h0 60e-6 --b0 120e-6 --l 3e-3 --E 1.2 --nu 0.45 "
              "--rho-f 1000 --mu-f 1e-3 --omega 314.159 --p0 2000 --out {new}", 2,
       "--E in MPa by mistake: beta = 879"),
    _b("u13", "theory params --h0 60e-6 --b0 120e-6 --l 3e-3 --E 1.2 --nu 0.45 --rho-f 1000 "
              "--mu-f 1e-3 --omega 314.159 --p0 2000", 0, "theory params of that device (warning)"),
    _b("u14", "theory streaming --h0 60e-6 --b0 120e-6 --l 240e-6 --E 1.2e6 --nu 0.45 --rho-f 1000 "
              "--mu-f 1e-3 --omega 314.159 --p0 2000", 0, "a stubby device, eps_f 0.25 (warning)"),
    _b("u15", "theory streaming --Wo 2 --gamma 1 --h0 60e-6", 2, "groups and a device at once"),
    _b("u16", "compare {published} --case 2 1 --steps-per-cycle 40 --against {published} "
              "--against-case 3 0.5", 0, "two published-layout folders of different cases (note)"),
    # ------------------------------------------------------------------ issues 19/20: new methods, clusters
    _b("h1", "simulate --Wo 2 --gamma 1 --method harmonic-balance --harmonics 0 --out {new}", 2,
       "--harmonics 0"),
    _b("h2", "simulate --Wo 2 --gamma 1 --method harmonic-balance --init harmonic-balance --out {new}",
       2, "--init with harmonic balance (a time-domain flag; flow control is supported now)"),
    _b("h3", "sweep --Wo 1 --gamma 1 --method bogus --out {new}", 2, "an unknown sweep --method"),
    _b("h4", "simulate --Wo 2 --gamma 1 --init bogus --out {new}", 2, "an unknown --init"),
    _b("h5", "simulate --Wo 2 --gamma 1 --end-bc bogus --out {new}", 2, "an unknown --end-bc"),
    _b("h6", "simulate --Wo 2 --gamma 1 --stab-steps-per-cycle 2 --out {new}", 2,
       "--stab-steps-per-cycle below 4"),
    _b("h7", "simulate --Wo 2 --gamma 1 --method harmonic-balance --hb-max-time -1 --out {new}", 2,
       "a negative --hb-max-time (issue 26)", nothing=True),
    _b("h8", "simulate --Wo 2 --gamma 1 --method harmonic-balance --hb-init-state "
             "{missing_dir}/periodic_state.npz --out {new}", 2, "a missing --hb-init-state file",
       nothing=True),
    _b("h9", "simulate --Wo 2 --gamma 1 --method harmonic-balance --hb-init-state {file} --out {new}",
       2, "a --hb-init-state file that is not a periodic state", nothing=True),
    _b("m1", "sweep --Wo 1 --gamma 1 --engine mpi --out {new}", 2, "--engine mpi without mpiexec"),
    _b("m2", "sweep --Wo 1 --gamma 1 --engine bogus --out {new}", 2, "an unknown --engine"),
    _b("m3", "reproduce --quick --out {new} --task 99", 2, "--task beyond the plan"),
    _b("m4", "reproduce --quick --out {new} --tasks --task 0", 2, "--tasks and --task 0 at once"),
    _b("m5", "reproduce --quick --out {new} --emit-jobs pbs", 2, "an unknown scheduler"),
    _b("m6", "reproduce --quick --out {new} --emit-jobs slurm --ranks-per-task 0", 2,
       "--ranks-per-task 0"),
    _b("m7", "reproduce --quick --out {new} --ranks-per-task 2", 2, "--ranks-per-task without --emit-jobs"),
    _b("m8", "reproduce --quick --out {new} --emit-jobs slurm --container {missing_dir}/a.sif", 0,
       "a container image not on this machine (warning; the jobs run elsewhere)"),
    # ------------------------------------------------------------------ issue 25: real devices
    _b("q1", "simulate "
              "--h0 100e-6 --b0 200e-6 --l 10e-3 --E 1.5e6 --nu 0.49 --rho-f 1130 --mu-f 6e-3 "
              "--omega 628 --q0=-1e-6 --out {new}", 2, "a negative --q0",
       nothing=True),
    _b("q2", "simulate "
              "--h0 100e-6 --b0 200e-6 --l 10e-3 --E 1.5e6 --nu 0.49 --rho-f 1130 --mu-f 6e-3 "
              "--omega 628 --p0 1e4 --control flow --out {new}", 2,
       "--control flow with --p0 and no --q0", nothing=True),
    _b("q3", "theory streaming "
              "--h0 100e-6 --b0 200e-6 --l 10e-3 --E 1.5e6 --nu 0.49 --rho-f 1130 --mu-f 6e-3 "
              "--omega 628 --p0 1e4 --control flow", 2,
       "theory: --control flow with --p0 and no --q0"),
    _b("q4", "theory streaming "
              "--h0 100e-6 --b0 200e-6 --l 10e-3 --E 1.5e6 --nu 0.49 --rho-f 1130 --mu-f 6e-3 "
              "--omega 628 --q0 1e-6 --p0 1e4", 2, "both --p0 and --q0"),
    _b("q5", "sweep "
              "--h0 100e-6 --b0 200e-6 --l 10e-3 --E 1.5e6 --nu 0.49 --rho-f 1130 --mu-f 6e-3 "
              "--freq-hz 10,100 --omega 628 --p0 1e4 --out {new}", 2,
       "a device sweep with --omega beside --freq-hz", nothing=True),
    _b("q6", "sweep --Wo 1 --gamma 1 --freq-hz 10,100 --out {new}", 2,
       "--freq-hz with the groups", nothing=True),
    # ------------------------------------------------------------------ issue 27: nothing half-done
    _b("d1", "theory streaming --Wo 2 --Wo 3 --gamma 1", 2, "a flag given twice (was: the last one)"),
    _b("d2", "simulate --Wo 2 --gamma 1 --backflow --no-backflow --out {new}", 2,
       "--backflow and --no-backflow", nothing=True),
    _b("d3", "theory streaming --Wo 2 --gamma 1 --variant paper --theory published-script", 2,
       "two spellings of one flag"),
    _b("d4", "theory streaming --Wo 2 --gamma 1 --json --out {file}", 2,
       "theory --json --out an existing file (--out is honoured, was ignored)"),
    _b("d5", "theory streaming --Wo 2 --gamma 1 --overwrite", 2, "theory --overwrite without --out"),
    _b("d6", "theory streaming --Wo 1,2 --gamma 1 --nz 30", 2, "--nz with a theory sweep (no profiles)"),
    _b("d7", "simulate --Wo 2 --gamma 1 --method perturbation --cycles 3 --out {new}", 2,
       "a time-domain flag with the perturbation method (was a warning)", nothing=True),
    _b("d8", "simulate --Wo 2 --gamma 1 --method perturbation --harmonics 3 --out {new}", 2,
       "--harmonics with the perturbation method (named, not --steps-per-cycle)", nothing=True),
    _b("d9", "simulate --Wo 2 --gamma 1 --method harmonic-balance --init harmonic-balance "
             "--out {new}/a/b", 2, "a run the method refuses leaves no folder", slow=True, nothing=True),
    _b("d10", "simulate --Wo 2 --gamma 1 --method perturbation --write-published-layout --out {new}", 2,
       "--write-published-layout with the perturbation method: no folder left", nothing=True),
    _b("d11", "reproduce --quick --out {new} --tasks", 0, "--tasks makes no folder", nothing=True),
    _b("d12", "reproduce --quick --out {new} --tasks --check", 2, "--check with --tasks (it does nothing)",
       nothing=True),
    _b("d13", "reproduce --quick --out {new} --task 0 --theory paper", 2, "--theory with --task",
       nothing=True),
    _b("d14", "reproduce --quick --out {new} --partition short", 2, "--partition without --emit-jobs",
       nothing=True),
    _b("d15", "reproduce --quick --out {new} --emit-jobs slurm --sbatch-option array=0-3", 2,
       "--sbatch-option of an option the scripts set", nothing=True),
    _b("d16", "reproduce --quick --out {new} --emit-jobs slurm --sbatch-option mem", 2,
       "--sbatch-option without =VALUE", nothing=True),
    _b("d17", "reproduce --quick --out {new} --emit-jobs slurm --srun-mpi pm;x", 2,
       "--srun-mpi not a plugin name", nothing=True),
    _b("d18", "reproduce --quick --out {new} --emit-jobs slurm --sbatch-template {missing_dir}/t.sh", 2,
       "--sbatch-template missing", nothing=True),
    _b("d19", "reproduce --quick --out {jobs_edited} --emit-jobs slurm", 2,
       "an edited job script (regenerate with --overwrite)"),
    _b("d20", "reproduce --quick --out {jobs_edited_2} --emit-jobs slurm --overwrite", 0,
       "an edited job script, --overwrite: regenerated"),
    _b("d21", "figure 14 --preset tiny --out {grid_partial} --cached-only", 1,
       "a figure from an interrupted grid, --cached-only: refused, naming what is missing"),
    _b("d22", "figure 14 --preset tiny --out {grid_failed}", 1,
       "a figure from a grid with failed cases: drawn, and said (exit 1)"),
    _b("d23", "figure 14 --preset tiny --out {grid_partial} --dry-run", 0,
       "--dry-run counts the cached cases of a grid"),
    _b("d24", "reproduce --quick --preset tiny --out {new} --cached-only", 1,
       "reproduce --cached-only with nothing cached: the missing tasks listed"),
    _b("d25", "theory streaming --Wo 0.1:0.9:4000 --gamma 1 --out {full}/q.csv", 2,
       "a full disk (a 32 KB tmpfs): one line, the file named, nothing left", root=True),
    _b("d26", "sweep --Wo 1,2 --gamma 1 --preset tiny --quiet --out {full}/sweep", 2,
       "a sweep on a full disk: the kept rows said, no half map, no traceback", slow=True, root=True),
]


# --------------------------------------------------------------------------- fixtures
def _finished(d: Path) -> None:
    import theory
    from alefsi.case import Case, preset
    from alefsi.output.rundir import write_run_input
    from theory.params import paper_physical
    d.mkdir(parents=True)
    pc = paper_physical(2.0, 1.0)
    Z = np.linspace(0, 1, 21)
    th = theory.for_case(pc.dimensionless(), Z=Z)
    s = {"Z": Z, "P0_sim_re": th["P0a"].real, "P0_sim_im": th["P0a"].imag, "P1_sim": th["P1"],
         "UY1_sim": th["UY1"], "UZ1_sim": th["UZ1"], "UY_T0_sim": th["UY0a"].real,
         "UZ_T0_sim": th["UZ0a"].real, "case": {"dimensionless": pc.dimensionless().as_dict()},
         "steps": 48}
    (d / "summary.json").write_text(json.dumps({k: np.asarray(v).tolist() if isinstance(v, np.ndarray)
                                                else v for k, v in s.items()}))
    write_run_input(d, Case.paper(2.0, 1.0), preset("tiny"))


def _killed(d: Path, damaged: bool = False, with_checkpoint: bool = True) -> None:
    from alefsi.case import Case, preset
    from alefsi.output.rundir import run_key, write_run_input
    from alefsi.timedomain.checkpoint import STATE_FIELDS, save_checkpoint
    d.mkdir(parents=True)
    case, num = Case.paper(2.0, 1.0), preset("tiny")
    write_run_input(d, case, num)
    if not with_checkpoint:
        return
    if damaged:
        (d / "checkpoint.npz").write_bytes(b"PK\x03\x04 truncated")
    else:
        save_checkpoint(d, run_key(case, num), 12, {f: np.zeros(3) for f in STATE_FIELDS}, {}, {})


def _published(d: Path, n=41, n_st=51, spc=40, first=159) -> None:
    from theory.params import paper_physical
    pc = paper_physical(2.0, 1.0)
    d.mkdir(parents=True)
    z = np.linspace(0, 1, n_st)
    for c in range(first, first + n):
        ph = 2 * np.pi * (c + 1) / spc
        p = pc.p0 * (1 - z) * np.cos(ph)
        np.savetxt(d / f"pmean{c:06d}.csv", p[:, None], delimiter=",")
        np.savetxt(d / f"dispdata{c:06d}.csv", np.column_stack([1e-8 * p / pc.p0, 1e-7 * p / pc.p0]),
                   delimiter=",")
        np.savetxt(d / f"qin{c:06d}.csv", [[-1e-6, -1e-6, 1e-6, 1e-6]], delimiter=",")


def make_fixtures(root: Path, full_disk: bool = False) -> dict:
    """Every {placeholder} of CASES as a path under root; full_disk (root only): <full> is a
    mounted 32 KB tmpfs (fx["_mounted"]: unmount it when done)."""
    from alefsi.case import preset
    from alefsi.data.archive import write_bundle
    root = Path(root)
    fx = {"root": root, "file": root / "a_file.txt", "dir": root / "a_dir",
          "missing_dir": root / "no" / "such" / "folder"}
    fx["file"].write_text("not what you think\n")
    fx["dir"].mkdir()
    if os.geteuid() == 0:
        fx["ro"] = Path("/sys")                   # read-only even for root
    else:
        fx["ro"] = root / "read_only"
        fx["ro"].mkdir()
        fx["ro"].chmod(0o555)
    for name in ("finished", "killed", "killed_damaged", "runjson_only"):
        fx[name] = root / name
    _finished(fx["finished"])
    _killed(fx["killed"])
    _killed(fx["killed_damaged"], damaged=True)
    _killed(fx["runjson_only"], with_checkpoint=False)
    fx["runjson_trunc"], fx["runjson_edited"] = root / "rj_trunc", root / "rj_edited"
    for k in ("runjson_trunc", "runjson_edited"):
        _killed(fx[k])
    text = (fx["runjson_trunc"] / "run.json").read_text()
    (fx["runjson_trunc"] / "run.json").write_text(text[: len(text) // 2])
    d = json.loads((fx["runjson_edited"] / "run.json").read_text())
    d["numerics"]["nz"] = 64
    (fx["runjson_edited"] / "run.json").write_text(json.dumps(d))
    for name, content in (("trunc_summary", None), ("empty_summary", "{}")):
        fx[name] = root / name
        fx[name].mkdir()
        s = (fx["finished"] / "summary.json").read_text()
        (fx[name] / "summary.json").write_text(content if content is not None else s[: len(s) // 3])
    fx["sweep_done"] = root / "sweep_done"          # a sweep folder (its inputs and one row)
    fx["sweep_done"].mkdir()
    (fx["sweep_done"] / "sweep.json").write_text(json.dumps({
        "format": 1, "Wo": [1.0], "gamma": [1.0], "method": "perturbation",
        "numerics": preset("tiny").as_dict(), "beta": 0.0034, "eps": None, "control": "pressure"}))
    (fx["sweep_done"] / "sweep.csv").write_text("Wo,gamma\n1,1\n")
    fx["locked"] = root / "locked"                  # held by this (live) process
    from alefsi.output.lock import FolderLock
    fx["_lock"] = FolderLock(fx["locked"], "run folder").acquire()
    fx["logdir"] = root / "logdir"
    (fx["logdir"] / "run.log").mkdir(parents=True)
    _published_fixtures(root, fx)
    fx["bundle"] = write_bundle(fx["finished"], root / "bundle.zip")
    fx["notzip"] = root / "notzip.zip"
    fx["notzip"].write_text("hello")
    fx["zip_notbundle"] = root / "other.zip"
    with zipfile.ZipFile(fx["zip_notbundle"], "w") as z:
        z.writestr("readme.txt", "x")
    fx["tampered"] = root / "tampered.zip"
    with zipfile.ZipFile(fx["bundle"]) as z, zipfile.ZipFile(fx["tampered"], "w") as t:
        for n in z.namelist():
            t.writestr(n, z.read(n).replace(b'"steps": 48', b'"steps": 49'))
    _bad_cache(root, fx)
    _issue27_fixtures(root, fx, full_disk)
    return fx


def _fake_grid(runs, grid, keep=None, failed=()):
    """A figure's grid in a run cache as the sweep writes it, made-up numbers: its first `keep`
    cases; those at the indices `failed` failed."""
    from alefsi.output.rundir import write_json_atomic
    from alefsi.pipeline import sweep as sweeps
    g = dict(grid)
    Wos, gammas = g.pop("Wos"), g.pop("gammas")
    method, beta, eps = g.pop("method", "perturbation"), g.pop("beta", 0.0034), g.pop("eps", None)
    g.pop("profiles", None)
    folder = runs.grid_folder(**grid)
    inputs = sweeps._inputs(Wos, gammas, method, runs.numerics().with_(**g), beta, eps, "pressure")
    write_json_atomic(folder / sweeps.SWEEP_INPUT, inputs)
    rows = []
    for i, (Wo, gamma) in enumerate(sweeps.plan_grid(inputs)[:keep]):
        bad = i in failed
        row = {k: float("nan") if bad else 0.01 * (1 + i % 7) for k in sweeps.NUMERIC_COLUMNS}
        row.update(Wo=Wo, gamma=gamma, beta=beta, validity="failed" if bad else "ok",
                   validity_reasons="SolverError: made up" if bad else "",
                   Z_profile=np.linspace(0, 1, 5), P1_profile=np.full(5, np.nan if bad else 0.1))
        rows.append(row)
    sweeps._write_rows(rows, folder)


def _issue27_fixtures(root: Path, fx: dict, full_disk: bool) -> None:
    """Edited job scripts, interrupted and failed grids of Fig. 14, a full disk (root only)."""
    from alefsi import figures
    from alefsi.pipeline.runcache import RunCache
    for name in ("jobs_edited", "jobs_edited_2"):
        fx[name] = root / name
        (fx[name] / "jobs").mkdir(parents=True)
        (fx[name] / "jobs" / "figures.sbatch").write_text("#!/bin/bash\n# edited by hand\n")
    a, b = figures.grids(14)
    fx["grid_partial"], fx["grid_failed"] = root / "grid_partial", root / "grid_failed"
    runs = RunCache(fx["grid_partial"] / "runs", preset="tiny")
    _fake_grid(runs, a)
    _fake_grid(runs, b, keep=25)
    runs = RunCache(fx["grid_failed"] / "runs", preset="tiny")
    _fake_grid(runs, a)
    _fake_grid(runs, b, failed=(3, 50))
    fx["full"] = root / "full"
    fx["full"].mkdir()
    if full_disk and os.geteuid() == 0 and subprocess.run(["mount", "-t", "tmpfs", "-o", "size=32k", "tmpfs",
                                             str(fx["full"])], capture_output=True).returncode == 0:
        fx["_mounted"] = fx["full"]


def _published_fixtures(root: Path, fx: dict) -> None:
    variants = {"published": None, "pub_nan": ("pmean000160.csv", "nan\n" + "1.0\n" * 50),
                "pub_inf": ("pmean000170.csv", "1.0\n" * 20 + "inf\n" + "1.0\n" * 30),
                "pub_text": ("dispdata000165.csv", "1,2\nthree,four\n"),
                "pub_cols": ("pmean000161.csv", "1,2,3\n" * 51),
                "pub_rows": ("pmean000162.csv", "1.0\n" * 50),
                "pub_empty": ("pmean000163.csv", "")}
    for name, change in variants.items():
        fx[name] = root / name
        _published(fx[name])
        if change:
            (fx[name] / change[0]).write_text(change[1])
    fx["pub_gap"] = root / "pub_gap"
    _published(fx["pub_gap"])
    (fx["pub_gap"] / "qin000170.csv").unlink()
    fx["pub_short"] = root / "pub_short"
    _published(fx["pub_short"], n=3)
    fx["pub_zscaled"] = root / "pub_zscaled"
    _published(fx["pub_zscaled"])
    for f in fx["pub_zscaled"].glob("pmean*.csv"):
        p = np.loadtxt(f, delimiter=",")
        np.savetxt(f, np.column_stack([np.linspace(0, 1, p.size), p]), delimiter=",")


def _bad_cache(root: Path, fx: dict) -> None:
    """An output folder whose cached quick run has a truncated summary.json."""
    from alefsi.pipeline.runcache import RunCache
    fx["badcache"] = root / "badcache"
    d = RunCache(fx["badcache"] / "runs", preset="fast").run_dir(2.0, 1.0)
    d.mkdir(parents=True)
    (d / "summary.json").write_text('{"Z": [0, 1], "rmse": {')


# --------------------------------------------------------------------------- running
def new_path(case: Bad, fx: dict) -> Path:
    return fx["root"] / "new" / case.id


def argv_of(case: Bad, fx: dict) -> list:
    return [a.format(new=new_path(case, fx), **{k: str(v) for k, v in fx.items()}) for a in case.argv]


def run_case(case: Bad, fx: dict, timeout: float = 600) -> dict:
    """Run one case as a command: exit code, stderr lines, traceback?, the message."""
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    r = subprocess.run([ALEFSI, *argv_of(case, fx)], capture_output=True, text=True, timeout=timeout,
                       env=env, cwd=str(fx["root"]))
    err = [ln for ln in r.stderr.splitlines() if ln.strip()]
    tb = "Traceback (most recent call last)" in r.stderr + r.stdout
    msgs = [ln for ln in err if ln.startswith("alefsi")]
    out = [ln for ln in r.stdout.splitlines() if ln.startswith("alefsi")] or \
        [ln for ln in r.stdout.splitlines() if ln.strip()][:1]
    message = " / ".join(msgs) if msgs else (err[-1] if err else (out[0] if out else "(no message)"))
    message = message.replace(str(fx["root"]), "<tmp>")
    ok = r.returncode == case.expect and not tb and "Exception ignored" not in r.stderr
    if case.nothing and new_path(case, fx).exists():
        ok = False
        message += f" (left {new_path(case, fx).name} behind)"
    if case.expect != 0:
        errors = [ln for ln in err if "error:" in ln or "failed:" in ln]
        ok = ok and len(errors) == 1 and len(err) == len(errors) + sum("warning:" in ln for ln in err)
    return {"id": case.id, "code": r.returncode, "stderr_lines": len(err), "traceback": tb,
            "message": message, "ok": ok}


def _shown(case: Bad) -> str:
    """The command as in the table: fixtures by their placeholder names, <name>."""
    return "alefsi " + " ".join(a.replace("{new}", "NEW").replace("{", "<").replace("}", ">")
                                for a in case.argv)


def write_table(results: list, cases: dict, path: Path) -> None:
    lines = ["# Bad inputs and their messages", "",
             "Made by `bench/bad_inputs.py` (each row runs the command; `<name>` is a fixture the "
             "script makes: `<finished>` a finished run folder, `<killed>` a run folder with a "
             "resumable checkpoint, `<published>` a published-layout folder of 41 files, `pub_*` "
             "variants of it with one bad file, `<ro>` a read-only folder (`/sys` as root), "
             "`<file>` a regular file, `<dir>` an empty folder, `<jobs_edited>` an output folder "
             "whose jobs/figures.sbatch was edited by hand, `<grid_partial>` / `<grid_failed>` a "
             "run cache holding Fig. 14's grids, one interrupted after 25 of its 96 cases / with 2 "
             "failed cases, `<full>` a 32 KB tmpfs: a full disk, as root only).  Exit codes: 2 bad "
             "input, 1 a run that failed (or a figure whose data is incomplete), 0 accepted "
             "(warnings are shown).  `ok`: the expected exit code, no traceback (nor an 'Exception "
             "ignored' one), an error in exactly one line, and for a refused run no folder left "
             "behind.", "",
             f"{sum(r['ok'] for r in results)} of {len(results)} ok.", "",
             "| id | what | command | exit | message | ok |", "|---|---|---|---|---|---|"]
    for r in results:
        c = cases[r["id"]]
        msg = r["message"].replace("|", "\\|")
        cmd = _shown(c).replace("|", "\\|")
        lines.append(f"| {r['id']} | {c.what} | `{cmd}` | {r['code']} | {msg} | "
                     f"{'ok' if r['ok'] else '**NO**'} |")
    path.write_text("\n".join(lines) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "bad-inputs.md"))
    ap.add_argument("--fast", action="store_true", help="skip the cases that start a simulation")
    ap.add_argument("--only", default=None, help="comma-separated case ids")
    args = ap.parse_args(argv)
    todo = [c for c in CASES if not (args.fast and c.slow) and not (c.root and os.geteuid() != 0)]
    if args.only:
        keep = set(args.only.split(","))
        todo = [c for c in todo if c.id in keep]
    with tempfile.TemporaryDirectory(prefix="alefsi-bad-") as tmp:
        fx = make_fixtures(Path(tmp), full_disk=True)
        results = []
        try:
            for c in todo:
                if c.root and "_mounted" not in fx:
                    continue
                r = run_case(c, fx)
                results.append(r)
                print(f"{c.id:5s} exit {r['code']} {'ok ' if r['ok'] else 'NO '} {r['message'][:150]}",
                      flush=True)
        finally:
            if "_mounted" in fx:
                subprocess.run(["umount", str(fx["_mounted"])])
    write_table(results, {c.id: c for c in CASES}, Path(args.out))
    bad = [r["id"] for r in results if not r["ok"]]
    print(f"{len(results) - len(bad)} of {len(results)} ok; wrote {args.out}" +
          (f"; not ok: {', '.join(bad)}" if bad else ""))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
