# turnout — build, run, test.  Every target creates its own virtual environment on a fresh machine.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: run test test-all lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

## Main job: every track formulation coupled to the vehicle on both routes, side by side (and
## the modal cut-off study on the through route), on Dask: results/*.nc, one results/report.html
## with its figures and the agreement targets checked per route
run: $(STAMP)
	$(BIN)/turnout compare --route both --out results

## Lint, type-check and the test suite (slow checks excluded)
test: $(STAMP) lint
	$(BIN)/python -m pytest -m "not slow" -n 2 -q

## Everything, the slow checks included
test-all: $(STAMP) lint
	$(BIN)/python -m pytest -n 2 -q

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks
	$(BIN)/mypy

## Benchmarks: print figures (not timed tests); the first run computes and caches the modes
bench: $(STAMP)
	$(BIN)/python benchmarks/run.py
	$(BIN)/python benchmarks/turnout_model.py
	$(BIN)/python benchmarks/kernels.py
	$(BIN)/python benchmarks/formulations.py --steps 3000
	$(BIN)/python benchmarks/simulation.py --distance-m 1
	$(BIN)/python benchmarks/compare_dask.py

clean:
	rm -rf $(VENV) results .pytest_cache .ruff_cache .mypy_cache
