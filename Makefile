# Two commands on a fresh machine (python3, pip, make, gcc): `make test`, `make demo`.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: setup build test demo bench clean

setup: $(STAMP)

# the virtual environment is (re)made whenever the project's dependencies change
$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test,derive,plot,interop]'
	# Ecos (ecospy) needs Debian's libtbb12, and its wheel installs its ecos and proxyfmu
	# executables without execute bits
	ldconfig -p | grep -q 'libtbb\.so\.12 ' || (apt-get update -qq && apt-get install -y -qq libtbb12)
	$(PY) -c "import ecospy, pathlib; [p.chmod(0o755) for p in (pathlib.Path(ecospy.__file__).parent / 'binaries').iterdir() if p.suffix in ('', '.so')]"
	touch $@

build: $(STAMP)
	$(PY) build_fmus.py

test: build
	$(PY) -m pytest -q

# the paper scenario through the FMUs, Figure 1, and the tracking figures beside the baselines
demo: build
	$(VENV)/bin/hypersonic-cosim run build/HypersonicLoop.ssp --out results
	$(VENV)/bin/hypersonic-cosim plot results/results.csv --out results/figure1.png
	$(PY) -m closed_loop.report results/results.csv

bench: build
	$(PY) benchmarks/closed_loop_speed.py

clean:
	rm -rf build results $(VENV)
