# Two entry points (README): `make demo` (quick reproduction) and `make test` (the test suite).
# Both run the idempotent set-up first (Debian packages + .venv), so they work on a fresh Debian 12 machine as root.
PY ?= .venv/bin/python
OUT ?= out

.PHONY: setup test demo bench-theory container-check clean

setup:
	bash scripts/setup.sh

test:
	bash scripts/setup.sh --test
	$(PY) -m pytest -q -ra

demo: setup
	$(PY) -m alefsi.cli reproduce --quick --out $(OUT)

bench-theory: setup
	$(PY) bench/theory_speed.py

container-check:
	bash scripts/container-check $(OUT)/container

clean:
	rm -rf .pytest_cache build *.egg-info
