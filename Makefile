# Set-up and main jobs. Everything runs in .venv, created on first use.
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
# The shipped results: the `reduced` profile (5 seeds x 100k steps), complete in data/reduced/.
PROFILE ?= reduced
WORKERS ?= $(shell nproc)
EXPERIMENTS ?=
PYTEST_ARGS ?=
# The suite runs on every core (pytest-xdist); a module stays on one worker, so its module fixtures run once.
# Ray's tests run after it, alone: a Ray node gives up when it cannot start within 30 s, which a loaded machine exceeds.
TEST_WORKERS ?= auto
# make figures never trains unless asked: TRAIN=1 trains missing or stale runs first.
TRAIN ?=

.PHONY: venv lint test test-all figures tutorial sweep lab benchmark clean-build

$(VENV)/.installed: pyproject.toml constraints.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -c constraints.txt -e ".[report,test,lab,ray,lunar]"
	$(PY) -m ipykernel install --sys-prefix --name shadowrl --display-name "Python (shadowrl)" > /dev/null
	touch $@

venv: $(VENV)/.installed

# House rules first (ruff, configured in pyproject.toml): lint, then the formatter's layout, both checks only.
lint: venv
	$(VENV)/bin/ruff check shadowrl tests benchmarks scripts
	$(VENV)/bin/ruff format --check shadowrl tests benchmarks scripts

test: venv lint
	$(PY) -m pytest -m "not expensive and not ray" -n $(TEST_WORKERS) --dist loadscope $(PYTEST_ARGS)
	$(PY) -m pytest -m "ray and not expensive" $(PYTEST_ARGS)

test-all: venv
	$(PY) -m pytest -m "not ray" -n $(TEST_WORKERS) --dist loadscope $(PYTEST_ARGS)
	$(PY) -m pytest -m ray $(PYTEST_ARGS)

figures: venv
	$(PY) -m shadowrl figures --profile $(PROFILE) --workers $(WORKERS) $(if $(TRAIN),--train)

# The tutorial trains live (its teaching budget: 43 s on 2 cores, measured on a fresh clone); executed copy in build/notebooks/.
tutorial: venv
	$(PY) -m shadowrl figures --profile $(PROFILE) --notebooks 00_tutorial --build-dir build/notebooks

sweep: venv
	$(PY) -m shadowrl sweep --profile $(PROFILE) --workers $(WORKERS) $(if $(EXPERIMENTS),--experiments $(EXPERIMENTS)) $(if $(TIME_LIMIT),--time-limit $(TIME_LIMIT)) $(if $(STOP_AFTER),--stop-after $(STOP_AFTER))

lab: venv
	$(VENV)/bin/jupyter lab notebooks/00_tutorial.ipynb $(if $(filter 0,$(shell id -u)),--allow-root)

benchmark: venv
	$(PY) benchmarks/bench_throughput.py

clean-build:
	rm -rf build/
