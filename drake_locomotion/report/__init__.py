"""`make paper`: the paper's figures regenerated from fresh (or cached) app runs.

figures.py   what runs (the figures, their scenarios, the benchmarks) as app command lines
cache.py     the content key of a run
machine.py   where a run was measured
runner.py    runs the jobs as subprocesses, cached by key, with a progress bar
markdown.py  report.md from the summaries' JSON only
export.py    docs/report/: summaries, figures, report.md
make.py      all of it in one call (behind apps/report.py)
"""
