# Two commands on a fresh machine (python3, pip, make, gcc): `make test`, `make demo`.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: setup build test demo clean

setup: $(STAMP)

# the virtual environment is (re)made whenever the project's dependencies change
$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test,derive]'
	touch $@

build: $(STAMP)
	$(PY) build_fmus.py

test: build
	$(PY) -m pytest -q

demo: build
	@echo "make demo arrives with the closed loop (issue: SSP master and closed loop); built FMUs are in build/"

clean:
	rm -rf build results $(VENV)
