# Two entry points (README): `make demo` (quick reproduction) and `make test` (the test suite).
# Both run the idempotent set-up first (Debian packages + .venv), so they work on a fresh Debian 12 machine as root.
PY ?= .venv/bin/python
OUT ?= out

.PHONY: setup test test-fast demo bench-theory container-check clean

setup:
	bash scripts/setup.sh

test:
	bash scripts/setup.sh --test
	$(PY) -m pytest -q -ra

# the inner loop (< 90 s on 2 cores, warm form cache): structure, theory, configuration, every method's
# run writer and Python API on tiny meshes, harmonic balance's pieces (docs/testing.md)
FAST = tests/test_structure.py tests/test_theory.py tests/test_validate.py tests/test_sim_case.py \
       tests/test_amplitude.py tests/test_progress.py tests/test_newton_schemes.py \
       tests/test_run_writer.py tests/test_harmonic_balance.py
test-fast:
	$(PY) -m pytest -q -x $(FAST) -k "not second_order"

demo: setup
	$(PY) -m alefsi.cli reproduce --quick --out $(OUT)

bench-theory: setup
	$(PY) bench/theory_speed.py

container-check:
	bash scripts/container-check $(OUT)/container

clean:
	rm -rf .pytest_cache build *.egg-info
