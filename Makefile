# Two commands on a fresh machine (python3, pip, make, gcc): `make test`, `make demo`.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# Debian packages are installed with apt-get: as root directly, otherwise through sudo
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: setup loop build test demo campaign bench mutants docs clean

setup: $(STAMP)

# the virtual environment is (re)made whenever the project's dependencies change
$(STAMP): pyproject.toml setup.py hypersonic_cosim/registry.py
	@echo "make setup: creating $(VENV) and installing the project with its dependencies (a few minutes the first time)"
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test,derive,interop,docs]'
	@echo "make setup: installed; Debian's packages next"
	# Ecos (ecospy) needs Debian's libtbb12, and its wheel installs its ecos and proxyfmu
	# executables without execute bits
	ldconfig -p | grep -q 'libtbb\.so\.12 ' || $(SUDO) sh -c 'apt-get update -qq && apt-get install -y -qq libtbb12' || \
	  { echo "make setup: Ecos needs Debian's libtbb12 and apt-get could not install it (it needs root or sudo):" \
	    "run 'sudo apt-get install libtbb12', then make setup again" >&2; exit 1; }
	$(PY) -c "import ecospy, pathlib; [p.chmod(0o755) for p in (pathlib.Path(ecospy.__file__).parent / 'binaries').iterdir() if p.suffix in ('', '.so')]"
	# the native FMUs' win64 binaries are cross-compiled with Debian's mingw-w64; wine64 runs one in the tests
	# (optional: without it the test under wine is skipped, the DLL's export and import tables still tested)
	command -v x86_64-w64-mingw32-gcc >/dev/null || $(SUDO) sh -c 'apt-get update -qq && apt-get install -y -qq gcc-mingw-w64-x86-64' || \
	  { echo "make setup: the native FMUs' Windows binaries need Debian's gcc-mingw-w64-x86-64 and apt-get could not" \
	    "install it (it needs root or sudo): run 'sudo apt-get install gcc-mingw-w64-x86-64', then make setup again" >&2; exit 1; }
	[ -x /usr/lib/wine/wine64 ] || $(SUDO) sh -c 'apt-get update -qq && apt-get install -y -qq wine64' || \
	  echo "make setup: wine64 not installed: tests/test_native_layer.py skips the run under wine"
	touch $@

# the master's compiled loop, again where hypersonic_cosim/master/stepping.pyx changed since the install built it
loop: $(STAMP)
	$(PY) setup.py --quiet build_ext --inplace --build-temp build/setup --build-lib build/setup

build: loop
	$(PY) build_fmus.py

# a developer's check before a release: each mutant of tools/mutation_check.py must be killed
mutants: $(STAMP)
	$(PY) tools/mutation_check.py

test: build
	$(VENV)/bin/ruff check .
	$(PY) -m pytest -q

# the paper scenario through the FMUs, Figure 1, and the tracking figures beside the baselines
demo: build
	$(VENV)/bin/hypersonic-cosim run build/HypersonicLoop.ssp --out results
	$(PY) -m hypersonic_cosim.closed_loop.figure results/results.arrows --out results/figure1.png
	$(PY) -m hypersonic_cosim.closed_loop.report results/results.arrows
	# the second plant of the class: the coupled masses under their exported controller
	$(VENV)/bin/hypersonic-cosim run build/CoupledMasses.ssp --out results/coupled_masses
	$(PY) -m hypersonic_cosim.closed_loop.coupled_masses results/coupled_masses/results.arrows
	# a small dispersion campaign on the embedded Dask cluster (exit 1: some runs did not pass, still a result);
	# afresh each time: the FMUs were just rebuilt, and a campaign folder resumes only the same system
	rm -rf results/campaign
	$(VENV)/bin/hypersonic-cosim montecarlo build/HypersonicLoop.ssp --dispersions ssp/HypersonicLoop/dispersions.toml \
	  --runs 20 --seed 1 --out results/campaign || [ $$? -eq 1 ]

# the README's campaign: 1,000 runs of the paper scenario on the native FMUs (some 6 minutes on 2 cores)
campaign: build
	$(VENV)/bin/hypersonic-cosim montecarlo build/HypersonicLoopAllNative.ssp --dispersions ssp/HypersonicLoop/dispersions.toml \
	  --runs 1000 --seed 1 --out results/campaign1000 || [ $$? -eq 1 ]

# the documentation site (mkdocs.yml, docs/): broken links, anchors and pages left out of the nav fail it
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --site-dir build/site

bench: build
	$(PY) benchmarks/closed_loop_speed.py
	$(PY) benchmarks/native_speed.py
	$(PY) benchmarks/campaign_scaling.py
	$(PY) benchmarks/campaign_scaling.py --system build/HypersonicLoopAllNative.ssp --stop-time 60
	$(PY) benchmarks/cli_startup.py

clean:
	rm -rf build results $(VENV)
