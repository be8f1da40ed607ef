# jaxpallet: `make run` runs the main job, `make test` the tests. Both create .venv first.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-dev
BENCH  := $(VENV)/.installed-bench
DOCS   := $(VENV)/.installed-docs
IPOPT  := $(VENV)/.installed-ipopt

.DEFAULT_GOAL := help

.PHONY: help venv run test test-slow lint docs calibrate sweep bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev,view]'
	touch $(STAMP)

# cyipopt (the IPOPT peer of the benchmarks and its test) builds against the system's Ipopt
# (Debian: coinor-libipopt-dev, liblapack-dev, libblas-dev, pkg-config); without it the
# IPOPT test is skipped and says why.
$(IPOPT): $(STAMP)
	@if pkg-config --exists ipopt 2>/dev/null; then $(PY) -m pip install --quiet -e '.[dev,ipopt]' || echo "cyipopt did not build: the IPOPT test will be skipped"; \
	else echo "no Ipopt library (pkg-config ipopt): the IPOPT test will be skipped"; fi
	touch $(IPOPT)

$(BENCH): $(IPOPT)
	$(PY) -m pip install --quiet -e '.[dev,bench]'
	touch $(BENCH)

$(DOCS): $(STAMP)
	$(PY) -m pip install --quiet -e '.[dev,docs]'
	touch $(DOCS)

help: ## list the targets
	@awk 'BEGIN {FS = ":.*## "} /^[a-zA-Z_-]+:.*## / {printf "  make %-10s %s\n", $$1, $$2}' $(MAKEFILE_LIST)

venv: $(STAMP) ## create .venv and install jaxpallet (editable) with its dev and view extras

run: $(STAMP) ## run the paper experiment: 3-4-5 vs Fourier M0 = 8, 600 (ARGS="key=value ..." to override)
	$(PY) -m jaxpallet experiment=paper $(ARGS)

# The tests run in one process per core (pytest-xdist), each test file in one process, so
# that a module's fixtures are built once; TEST_WORKERS=0 runs them in this process.
TEST_WORKERS ?= auto
# The tests spend most of their time compiling (from a fresh cache 70% in XLA's backend,
# 15% tracing and lowering): they compile without LLVM's optimisations, which cuts the
# backend's share by about a third and slows the programs' runs by less than that; the
# programs are the same, their results the same to rounding. TEST_XLA_FLAGS= turns it off.
TEST_XLA_FLAGS ?= --xla_backend_optimization_level=0

test: $(IPOPT) ## run the tests (slow ones excluded), one process per core
	XLA_FLAGS="$(TEST_XLA_FLAGS) $$XLA_FLAGS" $(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile $(PYTEST_ARGS)

test-slow: $(IPOPT) ## run only the slow tests
	XLA_FLAGS="$(TEST_XLA_FLAGS) $$XLA_FLAGS" $(PY) -m pytest -m slow -n $(TEST_WORKERS) --dist loadfile $(PYTEST_ARGS)

lint: $(STAMP) ## ruff check, format check, and the import-layer contracts (lint-imports)
	$(PY) -m ruff check jaxpallet tests experiments
	$(PY) -m ruff format --check jaxpallet tests experiments
	$(VENV)/bin/lint-imports

docs: $(DOCS) ## build the documentation site (mkdocs, strict) into site/
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --site-dir site

calibrate: $(STAMP) ## refit the calibrated robot parameters to the paper's 3-4-5 figures
	$(PY) -m jaxpallet experiment=calibrate $(ARGS)

sweep: $(STAMP) ## sweep M = 3..600 with the best presets (Figure 18)
	$(PY) -m jaxpallet experiment=sweep_m $(ARGS)

bench: $(BENCH) ## benchmarks: evaluator, search quality against the best known and IPOPT, online planner -> experiments/bench/results.md
	$(PY) experiments/bench/run_all.py $(ARGS)

clean: ## remove the virtualenv and run outputs
	rm -rf $(VENV) outputs multirun site .pytest_cache
