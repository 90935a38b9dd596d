# `make test` and `make demo` do all the set-up on a fresh machine.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: test demo install clean

$(PY):
	$(PYTHON) -m venv $(VENV)

$(STAMP): $(PY) pyproject.toml
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

test: $(STAMP)
	$(PY) -m pytest -q

demo: $(STAMP)
	$(VENV)/bin/bezbeam run samples/pendulum.toml -o results/pendulum --render
	$(VENV)/bin/bezbeam compare samples/pendulum.toml samples/pendulum_ancf.toml -o results/figure2 -q
	$(VENV)/bin/bezbeam run samples/arch.toml -o results/arch -q
	$(VENV)/bin/bezbeam convert samples/arch_net.json results/arch/ancf.json --to ancf
	$(VENV)/bin/bezbeam convert results/arch/ancf.json results/arch/bezier.json --to bezier --check samples/arch_net.json

clean:
	rm -rf $(VENV) results
