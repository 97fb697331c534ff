"""The number of steps as a decision (beyond the paper, where it is an input): the
fewest steps of a gait segment for which the task is feasible.

The search walks down from the scenario's step count, which must plan: each try has one
step fewer and starts from the last feasible plan, resampled onto the new schedule
(`_warm_start`), and the search ends at the first count that does not plan (or at the
reach bound of Eq. 10, below which no plan exists). Walking down keeps every warm
start feasible-shaped; the tries that fail are the last one only. Feasibility is not
monotone in the count in general (a plan with fixed durations gets faster with fewer
steps), so the answer is the fewest steps in the run of feasible counts below the
given one.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from drake_locomotion.planning.long_term import LongTermResult, _solve_spec
from drake_locomotion.planning.plan import Plan
from drake_locomotion.planning.problem import ProblemSpec, long_term_spec
from drake_locomotion.scenario import Scenario


@dataclass
class StepCountTry:
    """One try of the search."""

    # Steps of the searched segment, and of the whole gait [-].
    segment_steps: int
    total_steps: int
    success: bool
    cost: float
    # Plan duration [s] and the try's solve time (wall clock) [s].
    duration_s: float
    solve_time_s: float
    status: str


@dataclass
class StepCountResult:
    """The fewest feasible steps and the search that found them."""

    # The plan with the fewest steps that plans, or None when even the given count fails.
    best: LongTermResult | None
    # The scenario with that step count.
    scenario: Scenario | None
    # The try that ended the search without planning, if any.
    failed: LongTermResult | None = None
    tries: list[StepCountTry] = field(default_factory=list)
    # Reach bound: fewer segment steps than this cannot cover the distance (Eq. 10) [-].
    lower_bound: int = 1
    # Process time of the whole search [s].
    cpu_time_s: float = 0.0

    def summary(self) -> dict:
        best = self.best
        return {
            "fewest_steps": (
                sum(s.steps for s in self.scenario.gait.segments) if best is not None else None
            ),
            "total_time_s": best.plan.duration if best is not None else None,
            "cost": best.result.cost if best is not None else None,
            "lower_bound_segment_steps": self.lower_bound,
            "search_cpu_time_s": self.cpu_time_s,
            "search_solve_time_s": sum(t.solve_time_s for t in self.tries),
            "tries": [dataclasses.asdict(t) for t in self.tries],
        }


def with_segment_steps(scenario: Scenario, segment: int, steps: int) -> Scenario:
    """`scenario` with gait segment `segment` (0-based, negative from the end) of `steps`
    steps."""
    segments = list(scenario.gait.segments)
    segments[segment] = dataclasses.replace(segments[segment], steps=steps)
    return dataclasses.replace(scenario, gait=dataclasses.replace(scenario.gait, segments=segments))


def reach_lower_bound(scenario: Scenario, segment: int) -> int:
    """The fewest steps of segment `segment` with which the steps can cover the
    start-target distance at robot.step_forward_max each (the first measured from the
    start foothold, the CoM within reach of the last) [-]."""
    d = np.asarray(scenario.task.target, float) - np.asarray(scenario.task.start, float)
    others = sum(
        s.steps
        for i, s in enumerate(scenario.gait.segments)
        if i != segment % len(scenario.gait.segments)
    )
    needed = math.ceil(float(np.linalg.norm(d)) / scenario.robot.step_forward_max - 1.0 - 1e-9)
    return max(1, needed - others)


def _warm_start(spec: ProblemSpec, plan: Plan) -> ProblemSpec:
    """`spec` with its guess taken from `plan`: CoM positions at the same fraction of the
    duration, footholds at the same fraction of the steps (on the terrain)."""
    s_old = (plan.times - plan.times[0]) / plan.duration
    t_new = spec.schedule.times
    s_new = t_new / t_new[-1]
    guess = np.column_stack([np.interp(s_new, s_old, plan.com_position[:, i]) for i in range(3)])
    guess[0] = spec.initial_position
    S_old, S_new = len(plan.footholds), len(spec.schedule.steps)
    u_old = (np.arange(S_old) + 0.5) / S_old
    u_new = (np.arange(S_new) + 0.5) / S_new
    feet = np.column_stack([np.interp(u_new, u_old, plan.footholds[:, i]) for i in range(3)])
    feet[:, 2] = spec.terrain.height(feet[:, 0], feet[:, 1])
    return dataclasses.replace(spec, guess_positions=guess, guess_footholds=feet)


def fewest_steps(scenario: Scenario, segment: int = -1, name: str = "") -> StepCountResult:
    """The fewest steps of gait segment `segment` for which `scenario` plans (see the
    module docstring), with every try's figures."""
    t0 = time.process_time()
    lower = reach_lower_bound(scenario, segment)
    n = scenario.gait.segments[segment].steps
    out = StepCountResult(best=None, scenario=None, lower_bound=lower)
    previous: LongTermResult | None = None
    while n >= lower:
        trial = with_segment_steps(scenario, segment, n)
        spec = long_term_spec(trial)
        if previous is not None:
            spec = _warm_start(spec, previous.plan)
        res = _solve_spec(spec, trial.solver, name)
        out.tries.append(
            StepCountTry(
                segment_steps=n,
                total_steps=len(spec.schedule.steps),
                success=res.success,
                cost=float(res.result.cost),
                duration_s=float(res.plan.duration),
                solve_time_s=float(res.result.solve_time_s),
                status=res.result.status,
            )
        )
        if not res.success:
            out.failed = res
            break
        out.best, out.scenario, previous = res, trial, res
        n -= 1
    out.cpu_time_s = time.process_time() - t0
    return out
