# `make test` and `make demo` do all the set-up on a fresh machine.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: test test-fast lint demo install warm clean

$(PY):
	$(PYTHON) -m venv $(VENV)

$(STAMP): $(PY) pyproject.toml
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	$(PY) -m compileall -q src
	$(PY) -m bezbeam.study.warm
	touch $(STAMP)

# Byte-compiled once here: an editable install writes no .pyc files, and where
# PYTHONDONTWRITEBYTECODE is set no run would either (each would compile about 70 modules,
# 0.12 s, benchmarks/time_to_result.py).
install: $(STAMP)

# Compile the numba kernels into their cache and, with numba.pycc, ahead of time into
# extension modules (install does it once): the first run after an installation then
# loads them instead of compiling, without numba (benchmarks/time_to_result.py).
warm: $(STAMP)
	$(PY) -m bezbeam.study.warm

# The test suite, with line coverage of isogeo and solver (>= 90 %, pyproject.toml).
test: $(STAMP)
	$(PY) -m pytest -q --cov --cov-report=term --durations=15

# The inner loop: everything but the tests marked slow in tests/conftest.py (fuzz volumes,
# the Radau cross-check, Dask clusters, the cold numba compile); no coverage.
test-fast: $(STAMP)
	$(PY) -m pytest -q -m "not slow" -p no:cacheprovider

# Lint, format and type gates (ruff, mypy on isogeo and solver).
lint: $(STAMP)
	@$(VENV)/bin/ruff check src tests benchmarks docs || { echo "lint gate failed: run '$(VENV)/bin/ruff check --fix'"; exit 1; }
	@$(VENV)/bin/ruff format --check src tests benchmarks docs || { echo "format gate failed: run '$(VENV)/bin/ruff format src tests benchmarks docs'"; exit 1; }
	@$(VENV)/bin/mypy || { echo "type gate failed: mypy on src/bezbeam/isogeo and src/bezbeam/solver"; exit 1; }
	@echo "lint, format and type gates passed"

demo: $(STAMP)
	$(VENV)/bin/bezbeam run samples/pendulum.toml -o results/pendulum --render
	$(VENV)/bin/bezbeam compare samples/pendulum.toml samples/pendulum_ancf.toml -o results/figure2 -q
	$(VENV)/bin/bezbeam run samples/arch.toml -o results/arch -q
	$(VENV)/bin/bezbeam run samples/arch_snap.toml -o results/arch_snap -q
	$(VENV)/bin/bezbeam run samples/column_buckling.toml -o results/column_buckling -q
	$(VENV)/bin/bezbeam convert samples/arch_net.json results/arch/ancf.json --to ancf
	$(VENV)/bin/bezbeam convert results/arch/ancf.json results/arch/bezier.json --to bezier --check samples/arch_net.json

clean:
	rm -rf $(VENV) results
