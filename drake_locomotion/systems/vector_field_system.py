"""The vector field guidance of the paper's Sec. 4 as a LeafSystem (Eq. 22-25, Fig. 6).

The abstract state holds the long-term plan being tracked, its `ReferencePath`, a plan
version, the mode ("track" or "halt"), the projection hint and counters. The `guidance`
output is computed from the `com_state` input and that state, so that the MPC solving
at time t sees the CoM at t:

- track: the desired velocity sequence ṽ_{k,1..n} of Eq. (24-25) along the long-term
  path (x-y; the z component is 0), ε the signed lateral deviation, and the reference
  time at the foot of the perpendicular. If |ε| > d (outside the convergence space), the
  output is already "halt".
- halt: the desired velocity is zero: the MPC brings the robot to a stop.

A periodic unrestricted update at the control period dt makes the mode persistent:
|ε| > d switches to "halt"; halted, once the horizontal CoM speed is below
`simulation.stop_speed` (or `mpc.replan_moving_after` after the halt whatever the speed,
`halted_may_replan`), the remaining task is re-planned (`_replan`): from the
measured CoM position and velocity, over the gait's steps from the one in progress, clear
of every obstacle including those only the MPC knew; on success the plan version is
bumped and the mode is back to "track", on failure the robot stays halted, the failure
is counted and the next attempt waits `REPLAN_RETRY_INTERVAL`. After `mpc.max_replans`
re-plans, or when the halted robot is still moving `mpc.halt_timeout` after the halt,
`gave_up` says why and the run ends.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from drake_locomotion.planning.check import is_feasible
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.plan import Plan
from drake_locomotion.reactive.vector_field import (
    ReferencePath,
    VectorFieldParams,
    desired_velocity_sequence_eq24_25,
    halted_may_replan,
    outside_convergence_space,
)
from drake_locomotion.scenario import Scenario

TRACK = "track"
HALT = "halt"
# After a failed re-plan, the next attempt waits this long [s].
REPLAN_RETRY_INTERVAL = 1.0


@dataclass(frozen=True, eq=False)
class Guidance:
    """What the vector field tells the MPC at one instant."""

    # Desired CoM velocities ṽ_{k,1..n} (Eq. 25), shape (n, 3), z = 0; zero when halted
    # [m/s].
    desired_velocity: np.ndarray
    # Signed lateral deviation ε from the long-term path, > 0 on the left [m].
    eps: float
    # Long-term time at the foot of the perpendicular [s].
    reference_time: float
    # "track" or "halt".
    mode: str
    # The long-term plan being tracked, and its version (bumped at every re-plan).
    plan: Plan
    plan_version: int
    # Arc length of the foot along the long-term path [m].
    arc_length: float

    def __deepcopy__(self, memo):
        # Immutable: Drake clones abstract values with deepcopy; sharing is safe.
        return self


@dataclass(frozen=True, eq=False)
class VectorFieldState:
    """The abstract state of `VectorFieldSystem` (immutable; replaced at each update)."""

    plan: Plan
    path: ReferencePath
    plan_version: int
    mode: str
    # Arc length of the last projection foot; the next projection searches from there,
    # so the foot moves forward monotonically [m].
    hint: float
    # Successful and failed re-plans [-].
    replans: int = 0
    replan_failures: int = 0
    # Largest |ε| seen at an update [m].
    max_abs_eps: float = 0.0
    # Simulated times of the halts and of the successful re-plans [s].
    halt_times: tuple = ()
    replan_times: tuple = ()
    # No re-plan is attempted before this time (after a failed one) [s].
    next_replan_time: float = 0.0
    # Why the run should end, or "": the re-plan budget (mpc.max_replans) is spent, or
    # the halted robot did not come to a stop within mpc.halt_timeout.
    gave_up: str = ""

    def __deepcopy__(self, memo):
        # Immutable: Drake clones abstract values with deepcopy; sharing is safe.
        return self


def reference_path_of(plan: Plan) -> ReferencePath:
    """The long-term plan's CoM knots as a `ReferencePath`."""
    return ReferencePath(plan.times, plan.com_position, plan.com_velocity)


def remaining_from_step(plan: Plan, tau: float) -> int:
    """The step of the scenario's gait (counted from its first) in progress at time
    `tau` of `plan` [s]: the plan's own step there (the last one in flight), offset by
    the step the plan itself started from (`plan.metadata["from_step"]`)."""
    sos = plan.step_of_sample
    k = int(np.clip(np.floor(tau / plan.dt), 0, len(sos) - 1))
    while k > 0 and sos[k] < 0:
        k -= 1
    return int(plan.metadata.get("from_step", 0)) + max(int(sos[k]), 0)


def heading_at(plan: Plan, tau: float) -> float:
    """The heading of `plan`'s step in progress at its time `tau` [s] (the last step's
    in flight) [rad]: the yaw the whole-body controller holds the torso to there."""
    sos = plan.step_of_sample
    k = int(np.clip(np.floor(tau / plan.dt), 0, len(sos) - 1))
    while k > 0 and sos[k] < 0:
        k -= 1
    return float(np.asarray(plan.headings, dtype=float)[max(int(sos[k]), 0)])


def stance_pair_after(solution) -> int | None:
    """The support pair (parity 0/1) the MPC stands on at its period after the one of
    `solution` (an MpcSolution, read by the vector field's update, whose re-plan the MPC
    takes up one period later): the pair of the solution's step, or of the next step
    when the solution was at its step's last sample. None without a stepping clock."""
    clock = getattr(solution, "clock", None)
    if clock is None:
        return None
    pair = int(clock.parity)
    if clock.sample_in_step + 1 >= clock.stance_samples + clock.aerial_samples:
        pair = 1 - pair
    return pair


def standing_after(solution) -> bool:
    """Whether the MPC's period after the one of `solution` (as `stance_pair_after`)
    is in its step's stance, short of the stance's last sample (True without a
    stepping clock)."""
    clock = getattr(solution, "clock", None)
    if clock is None:
        return True
    return clock.sample_in_step + 2 < clock.stance_samples


# With mpc.replan_at_landing, a halted robot whose step has a flight after its stance
# is re-planned when the MPC's next period is at most this many samples into the
# stance (from 1: the re-plan keeps the stance in progress, `Mpc.carried_state`) [-].
LANDING_SAMPLES = 2


def landed_after(solution) -> bool:
    """Whether the MPC's period after the one of `solution` (as `stance_pair_after`) is
    in the first LANDING_SAMPLES samples of a stance that a flight follows: a robot
    in a gait with flights that has just landed (False without a stepping clock)."""
    clock = getattr(solution, "clock", None)
    if clock is None or clock.aerial_samples == 0:
        return False
    return 1 <= clock.sample_in_step + 1 <= min(LANDING_SAMPLES, clock.stance_samples - 2)


def _feasible_planner(planner: Callable) -> Callable:
    """`planner` whose result also counts as a success when the solver stopped at its
    iteration limit with every constraint family within check.TOLERANCE (a feasible
    plan, not yet optimal): a re-plan from a landing needs a plan now, and on the
    measured foothold the SQP often runs out of iterations short of optimality only."""

    def plan(*args, **kwargs):
        result = planner(*args, **kwargs)
        violations = getattr(result, "violations", None)
        if not result.success and violations and is_feasible(violations):
            result = replace(result, success=True)
            result.plan.metadata["success"] = True
        return result

    return plan


def landed_foothold(solution, previous: bool = False):
    """The foothold the MPC's `solution` stands on (measured at the touchdown), or with
    `previous` the one of the step before (its clock's), or None."""
    if previous:
        clock = getattr(solution, "clock", None)
        foothold = None if clock is None else clock.previous_foothold
    else:
        foothold = getattr(solution, "current_foothold", None)
    return None if foothold is None else np.asarray(foothold, dtype=float)


def from_step_with_pair(scenario: Scenario, from_step: int, pair: int | None) -> int:
    """`from_step`, or a neighbouring step of the same gait segment, whose pair parity
    (from_step % 2: a plan of the remaining task alternates its pairs from there) is
    `pair`: the re-plan's first step stands on the feet that stand now, instead of
    swapping the stance and swing pairs mid-stride (None: `from_step`)."""
    if pair is None or from_step % 2 == pair:
        return from_step
    ends = np.cumsum([seg.steps for seg in scenario.gait.segments])
    segment = int(np.searchsorted(ends, from_step, side="right"))
    first = int(ends[segment - 1]) if segment > 0 else 0
    last = int(ends[segment]) - 1 if segment < len(ends) else from_step
    if from_step - 1 >= first:
        return from_step - 1
    if from_step + 1 <= last:
        return from_step + 1
    return from_step


class VectorFieldSystem(LeafSystem):
    """Eq. (22-25) guidance with halt and long-term re-plan (see the module docstring).

    Input ports:
        com_state (6): CoM position and velocity (c, ċ) [m, m/s].
    Output ports:
        guidance (abstract `Guidance`).
        deviation (1): the signed lateral deviation ε [m].
    """

    def __init__(
        self,
        scenario: Scenario,
        plan: Plan,
        horizon_samples: int,
        dt: float,
        planner: Callable = plan_long_term,
    ) -> None:
        """`horizon_samples` n and `dt` T [s]: the MPC's horizon and control period;
        `planner(scenario, *, start, start_velocity, from_step, extra_obstacles,
        start_heading)` (as `plan_long_term`) returns an object with `.plan` and
        `.success`."""
        super().__init__()
        self._scenario = scenario
        self._params = VectorFieldParams.from_config(scenario.vector_field)
        self._n = int(horizon_samples)
        self._dt = float(dt)
        self._planner = planner
        # The projection looks ahead of the hint by what the robot can cover over a
        # horizon plus twice the convergence space [m].
        self._search_window = (
            scenario.robot.com_speed_max * self._n * self._dt
            + 2.0 * self._params.convergence_distance
        )
        initial = VectorFieldState(
            plan=plan, path=reference_path_of(plan), plan_version=0, mode=TRACK, hint=0.0
        )
        self._state_index = self.DeclareAbstractState(AbstractValue.Make(initial))
        self.com_state_input = self.DeclareVectorInputPort(name="com_state", size=6)
        # Optional: the MPC's last solution; `mpc.max_consecutive_failures` failed solves
        # in a row halt the robot and re-plan (read in the periodic update only, so there
        # is no feedthrough from it).
        self.mpc_solution_input = self.DeclareAbstractInputPort(
            name="mpc_solution", model_value=AbstractValue.Make(None)
        )
        model = self._guidance_from(initial, plan.com_position[0], plan.com_velocity[0])
        # Both outputs depend on the CoM state and the abstract state only.
        depends = {
            self.input_port_ticket(self.com_state_input.get_index()),
            self.abstract_state_ticket(self._state_index),
        }
        self.guidance_output = self.DeclareAbstractOutputPort(
            name="guidance",
            alloc=lambda: AbstractValue.Make(model),
            calc=self._calc_guidance,
            prerequisites_of_calc=depends,
        )
        self.deviation_output = self.DeclareVectorOutputPort(
            name="deviation", size=1, calc=self._calc_deviation, prerequisites_of_calc=depends
        )
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            period_sec=self._dt, offset_sec=0.0, update=self._update
        )

    @property
    def horizon_samples(self) -> int:
        return self._n

    def get_state(self, context) -> VectorFieldState:
        """The `VectorFieldState` in this system's `context`."""
        return context.get_abstract_state(self._state_index).get_value()

    # -- outputs ---------------------------------------------------------------------
    def _guidance_from(self, state: VectorFieldState, c: np.ndarray, v: np.ndarray) -> Guidance:
        velocities, _, projection = desired_velocity_sequence_eq24_25(
            state.path,
            np.asarray(c)[:2],
            self._n,
            self._dt,
            self._params,
            hint=state.hint,
            search_window=self._search_window,
        )
        mode = state.mode
        if mode == TRACK and outside_convergence_space(projection.eps, self._params):
            mode = HALT
        desired = np.zeros((self._n, 3))
        if mode == TRACK:
            desired[:, :2] = velocities
        desired.setflags(write=False)
        return Guidance(
            desired_velocity=desired,
            eps=projection.eps,
            reference_time=projection.time,
            mode=mode,
            plan=state.plan,
            plan_version=state.plan_version,
            arc_length=projection.arc_length,
        )

    def _calc_guidance(self, context, output) -> None:
        x = self.com_state_input.Eval(context)
        output.set_value(self._guidance_from(self.get_state(context), x[:3], x[3:]))

    def _calc_deviation(self, context, output) -> None:
        output.SetFromVector([self.guidance_output.Eval(context).eps])

    # -- the periodic update ---------------------------------------------------------
    def _update(self, context, state) -> None:
        old = self.get_state(context)
        guidance = self.guidance_output.Eval(context)
        x = self.com_state_input.Eval(context)
        t = context.get_time()
        new = replace(
            old,
            hint=max(old.hint, guidance.arc_length),
            max_abs_eps=max(old.max_abs_eps, abs(guidance.eps)),
        )
        solution = (
            self.mpc_solution_input.Eval(context)
            if self.mpc_solution_input.HasValue(context)
            else None
        )
        failing = (
            solution is not None
            and solution.consecutive_failures >= self._scenario.mpc.max_consecutive_failures
        )
        if failing and self._scenario.mpc.replan_at_landing and old.replan_times:
            # The MPC takes a re-plan up one period later: failures of a solve made on the
            # plan before it do not halt the new one.
            failing = solution.time > old.replan_times[-1] + 0.5 * self._dt
        if failing and old.mode == TRACK:
            guidance = replace(guidance, mode=HALT)
        if guidance.mode == HALT:
            if old.mode == TRACK:
                new = replace(new, mode=HALT, halt_times=(*old.halt_times, t))
            speed = float(np.linalg.norm(x[3:5]))
            mpc = self._scenario.mpc
            halted_for = t - (new.halt_times[-1] if new.halt_times else t)
            stop_speed = self._scenario.simulation.stop_speed
            moving_after = mpc.replan_moving_after
            landed = mpc.replan_at_landing and landed_after(solution)
            if halted_may_replan(
                speed, halted_for, stop_speed, moving_after, standing_after(solution), landed
            ):
                if t >= old.next_replan_time:
                    if old.replans + old.replan_failures >= mpc.max_replans:
                        new = replace(
                            new,
                            gave_up=f"halted after {old.replans} re-plans and"
                            f" {old.replan_failures} failed ones (mpc.max_replans ="
                            f" {mpc.max_replans})",
                        )
                    else:
                        new = self._replan(
                            new,
                            x,
                            guidance.reference_time,
                            t,
                            stance_pair_after(solution),
                            landed_foothold(solution) if landed else None,
                            landed_foothold(solution, previous=True) if landed else None,
                        )
            elif halted_for > mpc.halt_timeout:
                new = replace(
                    new,
                    gave_up=f"halted {halted_for:.1f} s ago and still moving at {speed:.2f} m/s"
                    f" (mpc.halt_timeout = {mpc.halt_timeout} s)",
                )
        state.get_mutable_abstract_state(self._state_index).set_value(new)

    def _replan(
        self,
        state: VectorFieldState,
        x: np.ndarray,
        tau: float,
        t: float,
        pair: int | None = None,
        foothold=None,
        previous_foothold=None,
    ) -> VectorFieldState:
        """Re-plans the remaining task from the measured CoM state `x` (position,
        velocity) [m, m/s]: the gait's steps from the one in progress at long-term time
        `tau` [s] on, clear of every obstacle (those only the MPC knew included); back to
        tracking on success. When the remaining steps cannot reach the target, the whole
        gait schedule is tried from the same state. With `pair` (the support pair the
        MPC stands on when it takes the new plan up), the first step is moved by one
        within its gait segment where needed so that the new plan starts on that pair
        (`from_step_with_pair`). With `foothold` (the measured foothold of a stance
        just landed, `landed_after`), the new plan's first step stands there and the
        MPC starts that stance's clock anew (plan.metadata["stance_from_landing"]):
        the new plan's whole first stance absorbs the robot's lag; its first step's
        length is measured from `previous_foothold` (the foothold the robot took off
        from), as the MPC's is. The robot's yaw (the old plan's heading at `tau`) is
        the planner's `start_heading`: a halted robot beside a post is not re-planned
        turned into it (`problem.start_clear_heading_eq16`)."""
        from_step = from_step_with_pair(self._scenario, remaining_from_step(state.plan, tau), pair)
        unknown = [ob for ob in self._scenario.obstacles if not ob.known_to_planner]
        kwargs = dict(
            start=np.asarray(x[:3], dtype=float).copy(),
            start_velocity=np.asarray(x[3:6], dtype=float).copy(),
            extra_obstacles=unknown,
            start_heading=heading_at(state.plan, tau),
        )
        if foothold is not None:
            kwargs["first_foothold"] = np.asarray(foothold, dtype=float).copy()
            if previous_foothold is not None:
                kwargs["previous_foothold"] = np.asarray(previous_foothold, dtype=float).copy()
        planner = self._planner
        if foothold is not None:
            planner = _feasible_planner(planner)
        result = planner(self._scenario, from_step=from_step, **kwargs)
        whole = from_step_with_pair(self._scenario, 0, pair)
        if not result.success and foothold is not None and from_step - 2 > whole:
            # From a landing, one gait cycle more (the same pair first, in the same gait
            # segment) before the whole gait: the remaining steps may be too few to
            # reach the target, and the whole gait too many to converge.
            ends = np.cumsum([seg.steps for seg in self._scenario.gait.segments])
            segment = int(np.searchsorted(ends, from_step, side="right"))
            if segment == 0 or from_step - 2 >= int(ends[segment - 1]):
                result = planner(self._scenario, from_step=from_step - 2, **kwargs)
        if not result.success and from_step > whole:
            result = planner(self._scenario, from_step=whole, **kwargs)
        if not result.success:
            return replace(
                state,
                replan_failures=state.replan_failures + 1,
                next_replan_time=t + REPLAN_RETRY_INTERVAL,
            )
        if foothold is not None:
            result.plan.metadata["stance_from_landing"] = True
        return replace(
            state,
            plan=result.plan,
            path=reference_path_of(result.plan),
            plan_version=state.plan_version + 1,
            mode=TRACK,
            hint=0.0,
            replans=state.replans + 1,
            replan_times=(*state.replan_times, t),
        )
