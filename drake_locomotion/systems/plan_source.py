"""A stand-in for the MPC: a plan played back as MpcSolutions."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from drake_locomotion.planning.plan import Plan
from drake_locomotion.reactive.mpc import MpcSolution


class PlanSource(LeafSystem):
    """Plays a plan back as `MpcSolution`s, for driving `QuadrupedController` without
    the MPC (tests, debugging): the horizon is the whole plan shifted to start at
    `start_time` [s] (the robot stands before it and after the plan ends).

    Output ports:
        mpc_solution (abstract MpcSolution): refreshed every `plan.dt`.
    """

    def __init__(self, plan: Plan, start_time: float = 0.0):
        super().__init__()
        shifted = Plan(**{**plan.__dict__, "times": np.asarray(plan.times) + start_time})
        self._plan = shifted
        self._start = float(start_time)
        initial = self._solution(0.0)
        self._state = self.DeclareAbstractState(AbstractValue.Make(initial))
        self.mpc_solution_output = self.DeclareStateOutputPort(
            name="mpc_solution", state_index=self._state
        )
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            period_sec=plan.dt, offset_sec=0.0, update=self._update
        )

    @property
    def plan(self) -> Plan:
        """The plan with its times shifted by `start_time`."""
        return self._plan

    def _solution(self, t: float) -> MpcSolution:
        plan = self._plan
        k = int(np.clip(np.floor((t - plan.times[0]) / plan.dt + 1e-9), 0, plan.num_samples - 1))
        step = int(np.max(plan.step_of_sample[: k + 1], initial=0))
        in_stance = bool(plan.step_of_sample[k] >= 0)
        return MpcSolution(
            success=True,
            status="plan playback",
            solve_time_s=0.0,
            acceleration=plan.sample(t)[2],
            horizon=plan,
            current_foothold=plan.footholds[step].copy() if in_stance else None,
            in_stance=in_stance,
            step=step,
            first_step=0,
            time=t,
        )

    def _update(self, context, state) -> None:
        state.get_mutable_abstract_state(self._state).set_value(self._solution(context.get_time()))
