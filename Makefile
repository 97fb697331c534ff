# Two commands do all the set-up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python

.PHONY: demo test bench lint clean paper sweep

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $@

# Plans the paper's Fig. 7 walk, prints the summary and where the results are.
demo: $(VENV)/.installed
	$(PY) apps/plan.py --scenario_file scenarios/walk_flat.yaml --summary_json outputs/walk_flat/summary.json

# Every test, the closed-loop runs marked `slow` included (`-m "not slow"` skips them),
# spread over one pytest-xdist worker per core (TEST_JOBS=1 runs them in one process).
TEST_JOBS ?= auto
test: $(VENV)/.installed
	$(PY) -m pytest -n $(TEST_JOBS)

bench: $(VENV)/.installed
	$(PY) benchmarks/plan_bench.py

# Regenerates docs/report/ (report.md, figures, summaries) from runs of the apps and the
# benchmarks, each cached by content in outputs/report_cache: a second `make paper` with
# nothing changed only rewrites the report. PAPER_ARGS, e.g. '--jobs 2' or '--only walk_flat'.
PAPER_ARGS ?=
paper: $(VENV)/.installed
	$(PY) apps/report.py $(PAPER_ARGS)

# The point-mass push sweep (200 cases on a LocalCluster, one worker per core; a rerun
# resumes): results, success maps and summary in outputs/sweeps/push_point_mass/.
sweep: $(VENV)/.installed
	$(PY) apps/sweep.py --sweep_file scenarios/sweeps/push_point_mass.yaml

# ruff's lint and format checks on the whole tree (configured in pyproject.toml).
lint: $(VENV)/.installed
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

clean:
	rm -rf outputs .pytest_cache
