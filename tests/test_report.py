"""`make paper`'s machinery on a tiny subset: the report is written from the apps' runs,
every number in it comes from a summary file, a failed run shows with its reason, and a
second run reads everything from the cache."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import pytest

from drake_locomotion.report.cache import job_key
from drake_locomotion.report.figures import (
    FigureSpec,
    Job,
    jobs_of,
    jobs_of_scenario_file,
    merge_scenario_text,
)
from drake_locomotion.report.make import make_report
from drake_locomotion.report.runner import failure_reason

ROOT = Path(__file__).resolve().parents[1]
# walk_flat cut to three steps, so that its plan takes a fraction of a second.
TINY = (
    "{gait: {segments: [{kind: walking_trot, steps: 3, stance_duration: 0.5}]}, task:"
    " {target: [0.6, 0.0]}}"
)
# A scenario field that does not exist: apps/plan.py stops with "error: ...", exit 2.
BROKEN = "{task: {no_such_field: 1.0}}"
FIGURES = (
    FigureSpec(
        name="walk_flat",
        label="Fig. 7",
        case="walking trot, three steps",
        paper="CoM height 0.520-0.564 m, lateral sway < 2.8 cm",
        scenario_file="scenarios/walk_flat.yaml",
        scenario_text=TINY,
        runs=("plan",),
    ),
    FigureSpec(
        name="broken",
        label="beyond the paper",
        case="a scenario with an unknown field",
        paper="not reported",
        scenario_file="scenarios/walk_flat.yaml",
        scenario_text=BROKEN,
        runs=("plan",),
    ),
)

NUMBER = re.compile(r"\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
HEX = re.compile(r"[0-9a-f]{7,}(\+dirty)?")


def report_numbers(markdown: str) -> list[str]:
    """The numbers of a report outside code spans (commands, hashes) and link targets
    (file names)."""
    text = re.sub(r"``.*?``|`[^`\n]*`", " ", markdown)
    text = re.sub(r"\]\([^)]*\)", "]", text)
    return NUMBER.findall(text)


def summary_pool(summaries_dir: Path) -> tuple[list[float], set[str]]:
    """Every numeric value of the JSON files, and every number written inside their
    strings and keys (dates, labels, family names; not hashes)."""
    values: list[float] = []
    tokens: set[str] = set()

    def walk(node):
        if isinstance(node, dict):
            for key, value in node.items():
                tokens.update(NUMBER.findall(str(key)))
                walk(value)
        elif isinstance(node, list):
            for value in node:
                walk(value)
        elif isinstance(node, bool) or node is None:
            pass
        elif isinstance(node, (int, float)):
            values.append(float(node))
        elif isinstance(node, str) and not HEX.fullmatch(node):
            tokens.update(NUMBER.findall(node))

    for path in summaries_dir.glob("*.json"):
        walk(json.loads(path.read_text()))
    return values, tokens


def rounds_from(token: str, values: list[float]) -> bool:
    """True when `token` is some value rounded to the digits the token shows."""
    mantissa, _, exponent = token.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    tolerance = 0.5 * 10.0 ** (int(exponent or 0) - decimals)
    t = float(token)
    return any(
        math.isclose(abs(v), t, rel_tol=1e-12, abs_tol=tolerance * (1 + 1e-9)) for v in values
    )


def untraced(markdown: str, summaries_dir: Path) -> list[str]:
    values, tokens = summary_pool(summaries_dir)
    return [t for t in report_numbers(markdown) if t not in tokens and not rounds_from(t, values)]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """The tiny report made twice: (report dir, cache dir, first records, second records)."""
    base = tmp_path_factory.mktemp("report")
    kwargs = dict(
        root=ROOT,
        report_dir=base / "report",
        cache_dir=base / "cache",
        figures=FIGURES,
        benchmarks=(),
        progress=False,
        command="python apps/report.py",
    )
    _, first = make_report(**kwargs)
    first_md = (base / "report" / "report.md").read_text()
    _, second = make_report(**kwargs)
    return base / "report", base / "cache", first, second, first_md


def table_rows(markdown: str, header_start: str) -> list[list[str]]:
    lines = markdown.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(header_start))
    rows = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]])
    return rows


def test_the_table_and_the_images_are_written(report):
    report_dir, _, first, _, _ = report
    markdown = (report_dir / "report.md").read_text()
    rows = table_rows(markdown, "| figure | case | paper | here |")
    assert [r[0] for r in rows] == ["Fig. 7: walk_flat", "beyond the paper: broken"]
    walk = rows[0]
    assert "CoM height" in walk[3] and "n/a" not in walk[3]
    assert "apps/plan.py --scenario_file scenarios/walk_flat.yaml" in walk[5]
    png = report_dir / "figures" / "walk_flat.plan.plan.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"](figures/{png.name})" in markdown
    from PIL import Image

    with Image.open(png) as image:
        assert image.width <= 800
    summary = json.loads((report_dir / "summaries" / "walk_flat.plan.json").read_text())
    assert summary["status"] == "ok" and summary["summary"]["num_steps"] == 3
    assert summary["measured_at"] and summary["machine"]["cores"] >= 1
    # No replay or plan file is copied into the report.
    assert not list(report_dir.rglob("*.html")) and not list(report_dir.rglob("*.npz"))
    assert first[0]["status"] == "ok"


def test_every_number_in_the_report_comes_from_a_summary_file(report):
    report_dir = report[0]
    markdown = (report_dir / "report.md").read_text()
    numbers = report_numbers(markdown)
    # The walk's figures are in it: its step count and its CoM heights.
    summary = json.loads((report_dir / "summaries" / "walk_flat.plan.json").read_text())["summary"]
    assert len(numbers) > 20
    assert f"{summary['com_height_min']:.3g}" in numbers
    assert untraced(markdown, report_dir / "summaries") == []


def test_the_number_check_catches_a_typed_number(report):
    report_dir = report[0]
    markdown = (report_dir / "report.md").read_text()
    # A number no summary holds (a fixed one such as 0.107 can match a run's timing).
    values, tokens = summary_pool(report_dir / "summaries")
    number = f"{7.0 * max(abs(v) for v in values) + 1.2345:.4f}"
    assert number not in tokens
    typed = markdown + f"\n| walk_flat | {number} s by hand |\n"
    assert untraced(typed, report_dir / "summaries") == [number]


def test_a_failed_run_shows_as_failed_with_its_reason(report):
    report_dir, cache_dir, first, _, _ = report
    broken = next(r for r in first if r["job"] == "broken.plan")
    assert broken["status"] == "failed" and broken["exit_code"] == 2
    stderr = (cache_dir / "broken.plan" / "stderr.txt").read_text().strip().splitlines()
    assert stderr[-1].startswith("error:") and "no_such_field" in stderr[-1]
    assert broken["reason"] == f"exit code 2: {stderr[-1]}"
    row = table_rows((report_dir / "report.md").read_text(), "| figure | case | paper | here |")[1]
    assert "**failed**" in row[3] and "no_such_field" in row[3]


def test_the_second_run_reads_every_run_from_the_cache(report):
    report_dir, cache_dir, first, second, first_md = report
    assert [r["from_cache"] for r in first] == [False, False]
    assert [r["from_cache"] for r in second] == [True, True]
    assert [r["measured_at"] for r in second] == [r["measured_at"] for r in first]
    meta = json.loads((report_dir / "summaries" / "report.json").read_text())
    assert meta["cached"] == 2 and meta["runs"] == 2
    # The same numbers either way.
    assert [r["summary"] for r in second] == [r["summary"] for r in first]
    header = "| figure | case | paper | here |"
    second_md = (report_dir / "report.md").read_text()
    assert [r[3] for r in table_rows(second_md, header)] == [
        r[3] for r in table_rows(first_md, header)
    ]


def test_only_with_force_reruns_one_figure(report, tmp_path):
    report_dir, cache_dir, first, _, _ = report
    out = tmp_path / "report"
    _, records = make_report(
        root=ROOT,
        report_dir=out,
        cache_dir=cache_dir,
        figures=FIGURES,
        benchmarks=(),
        only=["walk_flat"],
        force=True,
        progress=False,
    )
    by_job = {r["job"]: r for r in records}
    assert by_job["walk_flat.plan"]["from_cache"] is False
    assert by_job["broken.plan"]["from_cache"] is True
    assert untraced((out / "report.md").read_text(), out / "summaries") == []


def _fake_root(root: Path) -> Job:
    for rel, text in {
        "apps/plan.py": "print('plan')\n",
        "scenarios/a.yaml": "a: {}\n",
        "drake_locomotion/x.py": "X = 1\n",
        "drake_locomotion/report/y.py": "Y = 1\n",
        "models/robot.urdf": "<robot/>\n",
    }.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    return Job(
        id="a.plan",
        figure="a",
        kind="plan",
        script="apps/plan.py",
        scenario_file="scenarios/a.yaml",
    )


def test_the_key_changes_with_what_a_run_reads_and_only_that(tmp_path):
    job = _fake_root(tmp_path)
    key = job_key(job, tmp_path)
    assert job_key(job, tmp_path) == key
    (tmp_path / "drake_locomotion/report/y.py").write_text("Y = 2\n")  # the report's own code
    assert job_key(job, tmp_path) == key
    other = Job(**{**job.__dict__, "scenario_text": "{task: {target: [1, 0]}}"})
    assert job_key(other, tmp_path) != key
    for rel in ("drake_locomotion/x.py", "models/robot.urdf", "scenarios/a.yaml", "apps/plan.py"):
        path = tmp_path / rel
        before = path.read_text()
        path.write_text(before + "# changed\n")
        assert job_key(job, tmp_path) != key, rel
        path.write_text(before)
        assert job_key(job, tmp_path) == key, rel


def test_failure_reason_prefers_the_error_line():
    stderr = (
        "INFO:drake:Meshcat listening at http://localhost:7000\nerror: a.yaml: task.x:"
        " unknown field\n"
    )
    assert (
        failure_reason(2, "", stderr, None) == "exit code 2: error: a.yaml: task.x: unknown field"
    )
    assert failure_reason(1, "termination   time limit\n", "", {"success": False}) == (
        "exit code 1: success: no (time limit)"
    )
    assert failure_reason(-9, "", "", None) == "exit code -9"


def test_multibody_runs_merge_the_plant_over_the_figure_text():
    figure = FigureSpec(
        name="w",
        label="",
        case="",
        paper="",
        scenario_file="scenarios/walk_flat.yaml",
        scenario_text="{simulation: {time_limit: 5.0}}",
        runs=("plan", "loop", "multibody"),
    )
    texts = {job.kind: job.scenario_text for job in jobs_of(figure)}
    assert texts["loop"] == "{simulation: {time_limit: 5.0}}"
    import yaml

    assert yaml.safe_load(texts["multibody"]) == {
        "simulation": {"time_limit": 5.0, "plant": "multibody"}
    }
    assert merge_scenario_text("{}", "{a: 1}") == "{a: 1}"


def test_an_unknown_only_name_is_a_one_line_error(tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            str(ROOT / "apps" / "report.py"),
            "--only",
            "no_such_figure",
            "--report_dir",
            str(tmp_path / "r"),
            "--cache_dir",
            str(tmp_path / "c"),
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: --only: unknown figure or run 'no_such_figure'")
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()


def test_scenario_file_selects_the_runs_of_that_file_only(tmp_path):
    jobs = [
        Job(id="a.plan", figure="a", kind="plan", script="apps/plan.py",
            scenario_file="scenarios/walk_flat.yaml"),
        Job(id="a.loop", figure="a", kind="loop", script="apps/simulate.py",
            scenario_file="scenarios/walk_flat.yaml"),
        Job(id="b.plan", figure="b", kind="plan", script="apps/plan.py",
            scenario_file="scenarios/jump_slope.yaml"),
        Job(id="bench.plan", figure="bench", kind="plan_bench",
            script="benchmarks/plan_bench.py", is_app=False),
    ]  # fmt: skip
    hits = jobs_of_scenario_file(jobs, ROOT / "scenarios" / "walk_flat.yaml", ROOT)
    assert hits == {"a.plan", "a.loop"}
    with pytest.raises(ValueError, match="no figure of the report runs this file"):
        jobs_of_scenario_file(jobs, ROOT / "scenarios" / "walk_long.yaml", ROOT)
    with pytest.raises(ValueError, match="no such file"):
        jobs_of_scenario_file(jobs, tmp_path / "none.yaml", ROOT)


def test_report_app_scenario_file_errors_and_summary_json(tmp_path):
    def report_app(*args):
        return subprocess.run(
            [sys.executable, str(ROOT / "apps" / "report.py"), *args,
             "--report_dir", str(tmp_path / "r"), "--cache_dir", str(tmp_path / "c")],
            capture_output=True, text=True, cwd=ROOT,
            env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
        )  # fmt: skip

    for args in (["--scenario_file", "scenarios/examples.yaml"], ["--no_such_flag"]):
        proc = report_app(*args)
        assert proc.returncode == 2, proc.stderr
        assert proc.stderr.startswith("error: ")
        assert len(proc.stderr.strip().splitlines()) == 1
        assert not (tmp_path / "r").exists()

    summary = tmp_path / "s" / "report.json"
    proc = report_app("--only", "biped_walk.plan", "--summary_json", str(summary))
    assert proc.returncode == 0, proc.stderr
    data = json.loads(summary.read_text())
    by_job = {r["job"]: r for r in data["records"]}
    assert data["runs"] == len(by_job) and data["failed"] == 0
    assert by_job["biped_walk.plan"]["status"] == "ok"
    assert by_job["biped_walk.plan"]["from_cache"] is False
    assert Path(data["report"]).is_file()


def test_simd_kernels_name_the_build_piqp_loads():
    """The machine record's "simd" is the instruction set of the PIQP build in use (the
    kernels that decide a program's last bits)."""
    from piqp import instruction_set

    from drake_locomotion.report.machine import machine_info, simd_kernels

    kernels = simd_kernels()
    assert kernels in ("avx512", "avx2", "baseline")
    assert (kernels == "avx512") == bool(instruction_set.avx512f)
    assert machine_info(ROOT)["simd"] == kernels
