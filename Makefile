# Two commands do all the set-up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python

.PHONY: demo test bench lint clean

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $@

# Plans the paper's Fig. 7 walk, prints the summary and where the results are.
demo: $(VENV)/.installed
	$(PY) apps/plan.py --scenario_file scenarios/walk_flat.yaml --summary_json outputs/walk_flat/summary.json

# Every test, the closed-loop runs marked `slow` included (`-m "not slow"` skips them).
test: $(VENV)/.installed
	$(PY) -m pytest

bench: $(VENV)/.installed
	$(PY) benchmarks/plan_bench.py

# ruff's lint and format checks on the whole tree (configured in pyproject.toml).
lint: $(VENV)/.installed
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

clean:
	rm -rf outputs .pytest_cache
