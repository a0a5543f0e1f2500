#!/usr/bin/env bash
# One-time set-up on Debian 12 (bookworm) as root: legacy FEniCS from Debian + a venv that sees it.
# Idempotent; used by `make setup` (and so by `make test`, `make demo` and .ci/run).
set -euo pipefail
cd "$(dirname "$0")/.."

DEBS="python3-dolfin python3-mshr python3-scipy python3-matplotlib python3-venv python3-pip openmpi-bin"
# --test (make test): also a headless browser for the report test (tests/test_report.py)
if [ "${1:-}" = "--test" ]; then DEBS="$DEBS chromium"; fi
missing=""
for p in $DEBS; do   # installed, not only known (a removed package keeps its config: dpkg -s says 0)
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
  if [ "$(id -u)" != 0 ]; then
    echo "setup: missing Debian packages:$missing -- run as root (or: sudo apt-get install$missing)" >&2
    exit 1
  fi
  echo "setup: installing Debian packages:$missing"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  apt-get install -y -q --no-install-recommends $missing
fi

if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv (python3 from /usr/bin, --system-site-packages so dolfin is visible)"
  /usr/bin/python3 -m venv --system-site-packages .venv
fi
.venv/bin/python -m pip install -q --disable-pip-version-check -e '.[test]'
.venv/bin/python -c "import dolfin, mshr, theory, alefsi; print('setup: ok, dolfin', dolfin.__version__)"
