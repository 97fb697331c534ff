# Two commands do all the set-up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python

.PHONY: demo test bench lint clean sweep

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $@

# Plans the paper's Fig. 7 walk, prints the summary and where the results are.
demo: $(VENV)/.installed
	$(PY) apps/plan.py --scenario_file scenarios/walk_flat.yaml --summary_json outputs/walk_flat/summary.json

test: $(VENV)/.installed
	$(PY) -m pytest

bench: $(VENV)/.installed
	$(PY) benchmarks/plan_bench.py

# The point-mass push sweep (200 cases on a LocalCluster, one worker per core; a rerun
# resumes): results, success maps and summary in outputs/sweeps/push_point_mass/.
sweep: $(VENV)/.installed
	$(PY) apps/sweep.py --sweep_file scenarios/sweeps/push_point_mass.yaml

lint: $(VENV)/.installed
	$(VENV)/bin/ruff check drake_locomotion apps tests benchmarks

clean:
	rm -rf outputs .pytest_cache
