"""Where a result came from: package version, git commit, Python and the FEniCS stack, the host's cores.

`provenance()` is written into run.json, summary.json and bundles; `version_line()` is what
`alefsi --version` prints.  Nothing here imports dolfin or initialises PETSc (a collective call: rank
0 alone writing run.json would deadlock an MPI job): the versions come from the installed
distributions' metadata and PETSc's own from its petscversion.h.
No module-level state: every call looks again (the commit from the repository's files, "dirty" from
one `git status`, which is skipped under mpirun: a fork after MPI_Init hung the job).
"""
from __future__ import annotations

import os
import platform
import re
import subprocess
import sys
from importlib import metadata
from pathlib import Path

from alefsi import __version__
from alefsi.config import launcher

__all__ = ["provenance", "version_line", "git_commit", "package_version", "add_version_flag"]

# distribution names of the FEniCS stack as Debian installs them (key in the provenance dict -> names)
_DISTRIBUTIONS = {"dolfin": ("fenics-dolfin", "dolfin"), "mshr": ("mshr",),
                  "petsc4py": ("petsc4py",), "ffc": ("fenics-ffc",), "ufl": ("fenics-ufl",),
                  "numpy": ("numpy",), "scipy": ("scipy",), "matplotlib": ("matplotlib",)}


def package_version() -> str:
    return __version__


def _source_root() -> Path:
    return Path(__file__).resolve().parents[2]


def _git_dir(root: Path) -> Path | None:
    """The git directory of a checkout or of a worktree (whose .git is a 'gitdir: ...' file)."""
    dot = root / ".git"
    if dot.is_dir():
        return dot
    if dot.is_file():
        text = dot.read_text().strip()
        if text.startswith("gitdir:"):
            d = Path(text[len("gitdir:"):].strip())
            return d if d.is_absolute() else (root / d).resolve()
    return None


def _head_commit(gitdir: Path) -> str | None:
    """HEAD's commit read from the repository's files (no `git` process)."""
    head = (gitdir / "HEAD").read_text().strip()
    if not head.startswith("ref:"):
        return head or None                              # a detached HEAD
    ref = head[len("ref:"):].strip()
    common = gitdir
    if (gitdir / "commondir").is_file():                 # a worktree: refs live in the main .git
        common = (gitdir / (gitdir / "commondir").read_text().strip()).resolve()
    for base in (gitdir, common):
        if (base / ref).is_file():
            return (base / ref).read_text().strip()
    packed = common / "packed-refs"
    if packed.is_file():
        for ln in packed.read_text().splitlines():
            parts = ln.split()
            if len(parts) == 2 and parts[1] == ref:
                return parts[0]
    return None


def _under_mpi_launcher() -> bool:
    """A process started by mpirun: spawning `git` there can hang the job (fork after MPI_Init)."""
    return launcher.ranks() > 1


def _dirty(root: Path) -> bool | None:
    """Uncommitted changes to tracked files (None when `git` cannot be asked)."""
    if _under_mpi_launcher():
        return None
    try:
        st = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                            capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return bool(st.stdout.strip()) if st.returncode == 0 else None


def git_commit(root: Path | None = None) -> dict | None:
    """{"commit": sha, "dirty": bool or None} of the checkout the package runs from (None outside
    git).  The commit is read from the repository's files; `dirty` asks `git status` (not under an
    MPI launcher)."""
    root = _source_root() if root is None else Path(root)
    gitdir = _git_dir(root)
    if gitdir is None:
        return None
    try:
        sha = _head_commit(gitdir)
    except OSError:
        return None
    if not sha:
        return None
    return {"commit": sha, "dirty": _dirty(root)}


def _dist_version(names) -> str | None:
    for n in names:
        try:
            return metadata.version(n)
        except metadata.PackageNotFoundError:
            continue
    return None


def _petsc_version() -> str | None:
    """PETSc's own version from its petscversion.h (found through petsc4py's build configuration).

    Never imports petsc4py.PETSc: that initialises PETSc, a collective call, and a rank doing it
    alone (rank 0 writes run.json) deadlocks an MPI job."""
    try:
        import petsc4py  # the package only: PETSc is not initialised by this
        cfg = petsc4py.get_config()
    except Exception:                    # no petsc4py, or an odd build: the versions say enough
        return None
    d, arch = Path(cfg.get("PETSC_DIR", "")), cfg.get("PETSC_ARCH") or ""
    for h in (d / arch / "include" / "petscversion.h", d / "include" / "petscversion.h"):
        if h.is_file():
            text = h.read_text(errors="replace")
            parts = [re.search(rf"#define\s+PETSC_VERSION_{k}\s+(\d+)", text) for k in
                     ("MAJOR", "MINOR", "SUBMINOR")]
            if all(parts):
                return ".".join(m.group(1) for m in parts)
    return None


def _cores() -> dict:
    usable = None
    if hasattr(os, "sched_getaffinity"):
        usable = len(os.sched_getaffinity(0))
    return {"cpu_count": os.cpu_count(), "usable_cores": usable}


def provenance() -> dict:
    """Versions and host facts of this process (JSON-able)."""
    versions = {k: _dist_version(v) for k, v in _DISTRIBUTIONS.items()}
    versions["petsc"] = _petsc_version()
    return {"alefsi": package_version(), "git": git_commit(), "python": platform.python_version(),
            "python_executable": sys.executable, "versions": versions,
            "host": {"node": platform.node(), "platform": platform.platform(), **_cores()}}


def version_line() -> str:
    """`alefsi --version`: package version, commit, Python, dolfin/mshr/petsc4py."""
    g = git_commit()
    commit = ""
    if g is not None:
        commit = f" (git {g['commit'][:12]}{', modified' if g['dirty'] else ''})"
    v = {k: _dist_version(n) for k, n in _DISTRIBUTIONS.items() if k in ("dolfin", "mshr", "petsc4py")}
    stack = ", ".join(f"{k} {x or 'not installed'}" for k, x in v.items())
    return f"alefsi {package_version()}{commit}; Python {platform.python_version()}; {stack}"


def add_version_flag(parser) -> None:
    """`--version` on an argparse parser; the line is computed only when the flag is given."""
    import argparse

    class _Version(argparse.Action):
        def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                     help="print the version, git commit, Python and FEniCS versions and exit"):
            super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

        def __call__(self, parser, namespace, values, option_string=None):
            print(version_line())
            parser.exit(0)

    parser.add_argument("--version", action=_Version)
