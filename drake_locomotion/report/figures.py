"""What `make paper` runs: the paper's figures (and the cases beyond it) as app runs.

A `FigureSpec` names a scenario and what the paper reports for it; each of its `runs`
becomes one `Job`, a subprocess of an app (`apps/plan.py`, `apps/simulate.py`) or a
benchmark, whose `--summary_json` is the only thing the report reads back. The apps'
command lines are the contract: nothing here imports the planners or the simulation.
"""

from __future__ import annotations

import json
import shlex
from dataclasses import dataclass, field
from pathlib import Path

import yaml

# Run kinds of a figure, and the app each one runs.
RUN_KINDS = ("plan", "loop", "multibody")
RUN_TITLES = {
    "plan": "long-term plan",
    "loop": "closed loop, point mass",
    "multibody": "closed loop, full physics",
}
PLAN_APP = "apps/plan.py"
SIMULATE_APP = "apps/simulate.py"
# Scenario text that switches a run to the MultibodyPlant quadruped.
MULTIBODY_TEXT = "{simulation: {plant: multibody}}"
# Longest a single run may take before it counts as failed [s].
DEFAULT_TIMEOUT_S = 1800.0


@dataclass(frozen=True)
class FigureSpec:
    """One figure of the report: a scenario, what the paper shows, the runs to make."""

    # Scenario name; also the figure's id in --only and in file names.
    name: str
    # The paper's label ("Fig. 7"), or "beyond the paper".
    label: str
    # The case in words.
    case: str
    # What the paper reports for it (its numbers as the paper gives them).
    paper: str
    # Scenario file, relative to the repository root.
    scenario_file: str
    # Scenario in the file (None: the apps' default, the one named after the file).
    scenario_name: str | None = None
    # YAML merged over the scenario for every run ("{}": none).
    scenario_text: str = "{}"
    # Which of RUN_KINDS to make.
    runs: tuple[str, ...] = ("plan", "loop")
    # Extra figures to show in the "here" column: (label, run kind, dotted summary key).
    highlights: tuple[tuple[str, str, str], ...] = ()


@dataclass(frozen=True)
class Job:
    """One subprocess: an app or a benchmark, and what it leaves behind."""

    # Unique id, "<figure>.<run>" or "bench.<name>"; the cache entry's folder name.
    id: str
    # The figure it belongs to ("bench" for the timing tables).
    figure: str
    # One of RUN_KINDS, or "plan_bench" / "mpc_bench".
    kind: str
    # The script, relative to the repository root.
    script: str
    # Scenario file and name (apps only).
    scenario_file: str | None = None
    scenario_name: str | None = None
    # The --scenario_text passed (apps only).
    scenario_text: str = "{}"
    # Further arguments, as given to the script.
    args: tuple[str, ...] = ()
    # PNG files the run writes into its --output_dir, to copy into the report.
    images: tuple[str, ...] = ()
    # Longest the run may take [s].
    timeout_s: float = DEFAULT_TIMEOUT_S
    # Apps take --summary_json and --output_dir; benchmarks take --json.
    is_app: bool = True
    # Files (relative to the root) whose bytes the run also depends on, beyond the
    # package, the models and the script (e.g. every scenario file for a benchmark).
    inputs: tuple[str, ...] = field(default_factory=tuple)

    def argv(self, summary_json: str, output_dir: str) -> list[str]:
        """The script's arguments (without the interpreter) for one run."""
        if not self.is_app:
            return [self.script, *self.args, "--json", summary_json]
        argv = [self.script, "--scenario_file", self.scenario_file]
        if self.scenario_name is not None:
            argv += ["--scenario_name", self.scenario_name]
        if self.scenario_text != "{}":
            argv += ["--scenario_text", self.scenario_text]
        return argv + [*self.args, "--summary_json", summary_json, "--output_dir", output_dir]

    def command(self) -> str:
        """The command a user types to reproduce the run (shell-quoted)."""
        if not self.is_app:
            return shlex.join(["python", self.script, *self.args])
        argv = ["python", self.script, "--scenario_file", self.scenario_file]
        if self.scenario_name is not None:
            argv += ["--scenario_name", self.scenario_name]
        if self.scenario_text != "{}":
            argv += ["--scenario_text", self.scenario_text]
        visible = [a for a in self.args if a != "--no_progress"]
        return shlex.join(argv + visible)


def merge_scenario_text(base: str, extra: str) -> str:
    """Two --scenario_text mappings merged (extra wins), as one flow-style YAML text."""
    if base.strip() in ("", "{}"):
        return extra
    if extra.strip() in ("", "{}"):
        return base

    def merge(a: dict, b: dict) -> dict:
        out = dict(a)
        for key, value in b.items():
            out[key] = (
                merge(out[key], value)
                if isinstance(value, dict) and isinstance(out.get(key), dict)
                else value
            )
        return out

    merged = merge(yaml.safe_load(base) or {}, yaml.safe_load(extra) or {})
    return json.dumps(merged, separators=(", ", ": "))


def jobs_of(figure: FigureSpec) -> list[Job]:
    """The figure's runs as jobs, in RUN_KINDS order."""
    jobs = []
    for kind in figure.runs:
        if kind not in RUN_KINDS:
            raise ValueError(
                f"figure {figure.name}: unknown run kind {kind!r} (expected one of"
                f" {', '.join(RUN_KINDS)})"
            )
        common = dict(
            id=f"{figure.name}.{kind}",
            figure=figure.name,
            kind=kind,
            scenario_file=figure.scenario_file,
            scenario_name=figure.scenario_name,
        )
        if kind == "plan":
            jobs.append(
                Job(
                    script=PLAN_APP,
                    scenario_text=figure.scenario_text,
                    images=("plan.png",),
                    **common,
                )
            )
        else:
            text = figure.scenario_text
            if kind == "multibody":
                text = merge_scenario_text(text, MULTIBODY_TEXT)
            jobs.append(
                Job(
                    script=SIMULATE_APP,
                    scenario_text=text,
                    args=("--no_progress",),
                    images=("run.png",),
                    **common,
                )
            )
    return jobs


# The paper's figures (Sec. 5; the reported figures as in /DESIGN.md "What the paper
# reports"), then the cases beyond it that have a scenario file.
PAPER_FIGURES = (
    FigureSpec(
        name="walk_flat",
        label="Fig. 7",
        case="walking trot (0, 0) -> (2, 0), T_step 0.5 s, nominal CoM height 0.54 m",
        paper="CoM height 0.520-0.564 m (±3.7 %), lateral sway < 2.8 cm, CoP close to the"
        " footholds",
        scenario_file="scenarios/walk_flat.yaml",
        runs=("plan", "loop", "multibody"),
    ),
    FigureSpec(
        name="jump_slope",
        label="Fig. 8",
        case="flying trot on a 5° slope (0, 0) -> (2.5, 0), support 0.4 s + aerial 0.3 s",
        paper="aerial phases with c̈ = g; spring-like (SLIP) CoM motion",
        scenario_file="scenarios/jump_slope.yaml",
        highlights=(("c̈ = g in flight, violation", "plan", "max_violation.acceleration_eq8"),),
        # Under full physics since round 12 (the take-off angular momentum): reaches.
        runs=("plan", "loop", "multibody"),
    ),
    FigureSpec(
        name="step_transition",
        label="Fig. 9",
        case="walk -> jump -> walk over a 0.23 m step",
        paper="feasible traversal; transition timing set by hand",
        scenario_file="scenarios/step_transition.yaml",
        highlights=(("terrain violation", "plan", "max_violation.terrain_eq15"),),
    ),
    FigureSpec(
        name="push_recovery",
        label="Fig. 10-11",
        case="reactive walk, 30 planned steps, pushes of 0.3 m/s² in steps 1-3, 10, 20, 30, 35-36",
        paper="target reached after 40 steps; spatial path kept, timing about 2 s late",
        scenario_file="scenarios/push_recovery.yaml",
        runs=("plan", "loop", "multibody"),
    ),
    FigureSpec(
        name="online_obstacle",
        label="Fig. 10",
        case="a horizontal cylinder the long-term plan does not know",
        paper="avoided online",
        scenario_file="scenarios/online_obstacle.yaml",
    ),
    FigureSpec(
        name="obstacle_target",
        label="Fig. 12-13",
        case="target (3.5, 0.5) around a vertical cylinder at (1.0, 0.25)",
        paper="target reached within 4 cm (estimated state)",
        scenario_file="scenarios/obstacle_target.yaml",
        runs=("plan", "loop", "multibody"),
    ),
)
BEYOND_FIGURES = (
    FigureSpec(
        name="walk_long",
        label="beyond the paper",
        case="30-step walking trot (0, 0) -> (6, 0), the plan of Fig. 10-11 without pushes",
        paper="not reported",
        scenario_file="scenarios/walk_long.yaml",
    ),
    FigureSpec(
        name="duck_under",
        label="beyond the paper",
        case="walking trot under a horizontal cylinder known to the planner; the CoM ducks",
        paper="not reported",
        scenario_file="scenarios/duck_under.yaml",
    ),
    FigureSpec(
        name="obstacle_dead_ahead",
        label="beyond the paper",
        case="a vertical cylinder centred on the start-target line; the guess detours both ways",
        paper="not reported",
        scenario_file="scenarios/obstacle_dead_ahead.yaml",
    ),
    FigureSpec(
        name="big_push",
        label="beyond the paper",
        case="a push out of the convergence space: halt and long-term re-plan (end of Sec. 4)",
        paper="described, not shown",
        scenario_file="scenarios/big_push.yaml",
    ),
    FigureSpec(
        name="biped_walk",
        label="beyond the paper",
        case="biped gait: point support, no support-line constraint",
        paper="formulated (Fig. 3), not shown",
        scenario_file="scenarios/biped_walk.yaml",
    ),
    FigureSpec(
        name="pace_walk",
        label="beyond the paper",
        case="pace: the support line along the same-side feet",
        paper="not reported",
        scenario_file="scenarios/pace_walk.yaml",
    ),
    FigureSpec(
        name="duck_under_torso",
        label="beyond the paper",
        case="the torso box kept clear: a cylinder below the torso's top, above the CoM",
        paper="named as a limit (the torso geometry is not considered)",
        scenario_file="scenarios/duck_under_torso.yaml",
    ),
    FigureSpec(
        name="online_duck_torso",
        label="beyond the paper",
        case="the same cylinder known to the MPC only: its torso rows duck the robot",
        paper="not reported",
        scenario_file="scenarios/online_duck_torso.yaml",
    ),
    FigureSpec(
        name="jump_after_push",
        label="beyond the paper",
        case="walk -> jump -> walk, pushed late: the MPC jumps where the plan does",
        paper="not reported",
        scenario_file="scenarios/jump_after_push.yaml",
    ),
    FigureSpec(
        name="step_walk",
        label="beyond the paper",
        case="Fig. 9's 0.23 m step climbed by walking trot only (the default CoM band)",
        paper="not reported (the paper jumps it)",
        scenario_file="scenarios/step_walk.yaml",
        # The step climbed under full physics since round 19 (the swing's edge hold on
        # the measured foot, the straddle's pitch reference: both set by the file).
        runs=("plan", "loop", "multibody"),
    ),
)
FIGURES = PAPER_FIGURES + BEYOND_FIGURES

# The timing tables: the long-term solvers (sqp with its default repeats over every
# scenario and the step sweep; SNOPT and IPOPT once per scenario, as they take minutes on
# the long ones) and the MPC per control period (every MPC solver on walk_flat; the
# converged and real-time sqp modes on every reactive scenario).
BENCHMARKS = (
    Job(
        id="bench.plan_sqp",
        figure="bench",
        kind="plan_bench",
        script="benchmarks/plan_bench.py",
        args=("--solvers", "sqp"),
        is_app=False,
        inputs=("scenarios",),
    ),
    Job(
        id="bench.plan_nlp",
        figure="bench",
        kind="plan_bench",
        script="benchmarks/plan_bench.py",
        # The scenarios where SNOPT and IPOPT take seconds, not minutes (walk_long,
        # push_recovery and the obstacle cases take them minutes each).
        args=(
            "--solvers",
            "snopt,ipopt",
            "--repeats",
            "1",
            "--steps",
            "none",
            "--scenarios",
            "walk_flat,jump_slope,step_transition,biped_walk,pace_walk",
        ),
        is_app=False,
        inputs=("scenarios",),
    ),
    Job(
        id="bench.mpc_walk",
        figure="bench",
        kind="mpc_bench",
        script="benchmarks/mpc_bench.py",
        args=("--scenarios", "walk_flat", "--configs", "default,converged,rti1,rti2,snopt,ipopt"),
        is_app=False,
        inputs=("scenarios",),
    ),
    Job(
        id="bench.mpc_push",
        figure="bench",
        kind="mpc_bench",
        script="benchmarks/mpc_bench.py",
        args=(
            "--scenarios",
            "push_recovery,online_obstacle,big_push",
            "--configs",
            "default,converged",
        ),
        is_app=False,
        inputs=("scenarios",),
    ),
)


def all_jobs(figures=FIGURES, benchmarks=BENCHMARKS) -> list[Job]:
    """Every figure's jobs, then the benchmarks."""
    return [job for figure in figures for job in jobs_of(figure)] + list(benchmarks)


def select_jobs(jobs: list[Job], only: list[str] | None) -> set[str]:
    """The ids of the jobs `--only` names: a figure name (all its runs), a job id, or
    "bench" (every benchmark). Raises ValueError naming an unknown one."""
    if not only:
        return {job.id for job in jobs}
    chosen = set()
    for name in only:
        hits = {job.id for job in jobs if name in (job.id, job.figure)}
        if not hits:
            known = sorted({job.figure for job in jobs} | {job.id for job in jobs})
            raise ValueError(f"--only: unknown figure or run {name!r} (known: {', '.join(known)})")
        chosen |= hits
    return chosen


def jobs_of_scenario_file(jobs: list[Job], scenario_file: str | Path, root: Path) -> set[str]:
    """The ids of the jobs that run `scenario_file` (`--scenario_file`: the figures built
    from one file). Raises ValueError naming the file when it does not exist or no job
    runs it."""
    path = Path(scenario_file)
    if not path.is_absolute():
        path = Path.cwd() / path
    if not path.is_file():
        raise ValueError(f"{scenario_file}: --scenario_file: no such file")
    path = path.resolve()
    hits = {
        job.id for job in jobs if job.scenario_file and (root / job.scenario_file).resolve() == path
    }
    if not hits:
        used = sorted({job.scenario_file for job in jobs if job.scenario_file})
        raise ValueError(
            f"{scenario_file}: --scenario_file: no figure of the report runs this file"
            f" (they run: {', '.join(used)})"
        )
    return hits


def figure_table(figures) -> list[dict]:
    """The figures as data (written to summaries/paper.json, read by the writer)."""
    return [
        {
            "name": f.name,
            "label": f.label,
            "case": f.case,
            "paper": f.paper,
            "runs": list(f.runs),
            "highlights": [list(h) for h in f.highlights],
        }
        for f in figures
    ]
