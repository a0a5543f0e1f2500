"""Where a result came from: package version, git commit, Python and the FEniCS stack, the host's cores.

`provenance()` is written into run.json, summary.json and bundles; `version_line()` is what
`alefsi --version` prints.  Nothing here imports dolfin: the versions of dolfin, PETSc and mshr are
read from the installed distributions' metadata (the modules are asked only when already imported).
No module-level state: every call looks again (cheap: one `git` call of at most a few ms).
"""
from __future__ import annotations

import os
import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path

__all__ = ["provenance", "version_line", "git_commit", "package_version", "add_version_flag"]

# distribution names of the FEniCS stack as Debian installs them (key in the provenance dict -> names)
_DISTRIBUTIONS = {"dolfin": ("fenics-dolfin", "dolfin"), "mshr": ("mshr",),
                  "petsc4py": ("petsc4py",), "ffc": ("fenics-ffc",), "ufl": ("fenics-ufl",),
                  "numpy": ("numpy",), "scipy": ("scipy",), "matplotlib": ("matplotlib",)}


def package_version() -> str:
    from . import __version__
    return __version__


def _source_root() -> Path:
    return Path(__file__).resolve().parents[1]


def git_commit(root: Path | None = None) -> dict | None:
    """{"commit": sha, "dirty": bool} of the checkout the package runs from, None outside git."""
    root = _source_root() if root is None else Path(root)
    if not (root / ".git").exists():
        return None
    try:
        sha = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                             text=True, timeout=10)
        if sha.returncode != 0:
            return None
        st = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                            capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return {"commit": sha.stdout.strip(), "dirty": bool(st.stdout.strip()) if st.returncode == 0
            else None}


def _dist_version(names) -> str | None:
    for n in names:
        try:
            return metadata.version(n)
        except metadata.PackageNotFoundError:
            continue
    return None


def _petsc_version() -> str | None:
    """PETSc's own version, when dolfin or petsc4py is already loaded (always so in a run)."""
    if "dolfin" not in sys.modules and "petsc4py.PETSc" not in sys.modules:
        return None                         # not loaded: do not pay for loading PETSc here
    try:
        from petsc4py import PETSc
        return ".".join(str(x) for x in PETSc.Sys.getVersion())
    except Exception:            # an odd petsc4py build: the distribution version still says enough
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
