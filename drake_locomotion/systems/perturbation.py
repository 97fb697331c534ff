"""The pushes of a scenario as a disturbance acceleration over time (paper Sec. 5.3).

A push is a constant extra CoM acceleration a_push [m/s²] (the force is m a_push) over
a window of time, the sum of all active pushes being the output:
- `time_window` [t0, t1] acts for t0 <= t < t1 [s];
- `steps` [first, last] (or [single]) acts over those steps' windows on the *nominal
  clock*: step i runs from s_i to s_{i+1}, s_i the long-term plan's stance start of step
  i, extended beyond the plan's last step by one `step_duration` per step. The nominal
  clock does not follow the robot: a robot running late is pushed at the planned times
  (the paper pushes "in steps 1-3, 10, 20, 30 and 35-36 with each step time of 0.5 s",
  35-36 beyond its 30 planned steps).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce, MultibodyPlant
from pydrake.systems.framework import LeafSystem

from drake_locomotion.quadruped import robot_in_plant
from drake_locomotion.scenario import Push


@dataclass(frozen=True)
class PushWindow:
    """One push resolved to times."""

    # Start time t0 and end time t1 of the window [s]; active for t0 <= t < t1.
    t0: float
    t1: float
    # Extra CoM acceleration (x, y, z) [m/s²].
    acceleration: np.ndarray


def nominal_step_start(step: int, step_start_times: np.ndarray, step_duration: float) -> float:
    """s_i, the nominal start of step i [s]: the plan's stance start, extended beyond
    the plan's last step by `step_duration` [s] per step."""
    starts = np.asarray(step_start_times, dtype=float)
    last = len(starts) - 1
    if step <= last:
        return float(starts[step])
    return float(starts[last] + (step - last) * step_duration)


def resolve_push(push: Push, step_start_times: np.ndarray, step_duration: float) -> PushWindow:
    """The time window of `push` (see the module docstring)."""
    acceleration = np.asarray(push.acceleration, dtype=float).reshape(3)
    if push.time_window:
        t0, t1 = (float(t) for t in push.time_window)
    else:
        first, last = int(push.steps[0]), int(push.steps[-1])
        if not 0 <= first <= last:
            raise ValueError(f"push steps must be 0 <= first <= last, got {push.steps}")
        t0 = nominal_step_start(first, step_start_times, step_duration)
        t1 = nominal_step_start(last + 1, step_start_times, step_duration)
    if not t1 >= t0:
        raise ValueError(f"push window must have t1 >= t0, got [{t0}, {t1}]")
    return PushWindow(t0, t1, acceleration)


class PerturbationSource(LeafSystem):
    """Outputs the sum of the active pushes' accelerations, a function of time only.

    Output ports:
        disturbance_acceleration (3): a_push [m/s²].
    """

    def __init__(
        self,
        pushes: Sequence[Push],
        step_start_times: np.ndarray,
        step_duration: float,
    ) -> None:
        """`step_start_times` [s]: the long-term plan's `Plan.step_start_times()`;
        `step_duration` [s]: the nominal duration of a step beyond the plan."""
        super().__init__()
        if len(step_start_times) == 0:
            raise ValueError("step_start_times must not be empty")
        self._windows = tuple(resolve_push(p, step_start_times, step_duration) for p in pushes)
        self.disturbance_output = self.DeclareVectorOutputPort(
            name="disturbance_acceleration",
            size=3,
            calc=self._calc_disturbance,
            prerequisites_of_calc={self.time_ticket()},
        )

    def push_windows(self) -> list[tuple[float, float, np.ndarray]]:
        """[(t0, t1, acceleration)] of every push [s, s, m/s²], in the scenario's order."""
        return [(w.t0, w.t1, w.acceleration.copy()) for w in self._windows]

    def acceleration_at(self, t: float) -> np.ndarray:
        """a_push(t) [m/s²]: the sum over the windows with t0 <= t < t1."""
        total = np.zeros(3)
        for w in self._windows:
            if w.t0 <= t < w.t1:
                total += w.acceleration
        return total

    def _calc_disturbance(self, context, output) -> None:
        output.SetFromVector(self.acceleration_at(context.get_time()))


def first_step_at_or_after(t: float, step: float) -> int:
    """The smallest k >= 0 with k * step >= t (in floating point, as the simulator's
    periodic step times k * step are compared with a window's edge) [-]."""
    k = max(int(np.ceil(t / step)), 0)
    while k > 0 and (k - 1) * step >= t:
        k -= 1
    while k * step < t:
        k += 1
    return k


class PushSteps(LeafSystem):
    """`PerturbationSource`'s acceleration for a discrete plant, held in a discrete
    state: a_push at the plant's step times k h, switched by an event at the step before
    each window edge (the plant's update at that step still reads the old value). Its
    output is the state, so that a plant step evaluates no Python when no edge passes
    (PerturbationSource's output is a function of time, computed at every step).

    Output ports:
        disturbance_acceleration (3): a_push(k h) [m/s²] at t in [k h, (k + 1) h).
    """

    # Period of the edge events: one firing each, within any run [s].
    _ONCE = 1.0e9

    def __init__(self, source: PerturbationSource, step: float) -> None:
        """`source`: the run's PerturbationSource; `step` [s]: the plant's time step."""
        super().__init__()
        self._source = source
        self._step = float(step)
        self._state = self.DeclareDiscreteState(3)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        steps = set()
        for t0, t1, _ in source.push_windows():
            for edge in (t0, t1):
                k = first_step_at_or_after(edge, self._step)
                if k > 0:
                    steps.add(k)
        for k in sorted(steps):
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=self._ONCE,
                offset_sec=(k - 1) * self._step,
                update=lambda context, state, k=k: self._switch(state, k),
            )
        self.disturbance_output = self.DeclareStateOutputPort(
            name="disturbance_acceleration", state_index=self._state
        )

    def _initialize(self, context, state) -> None:
        state.set_value(0, self._source.acceleration_at(context.get_time()))

    def _switch(self, state, k: int) -> None:
        state.set_value(0, self._source.acceleration_at(k * self._step))


class MultibodyPerturbation(LeafSystem):
    """A push as a force on the torso: F = m a_push, m the robot's total mass, applied at
    the point of the torso frame where the CoM is in the standing posture (so that a
    push does not pitch the robot by itself).

    Input ports:
        disturbance_acceleration (3): a_push [m/s²] (from `PerturbationSource`).
    Output ports:
        applied_spatial_force (abstract list of ExternallyAppliedSpatialForce): for the
            plant's `applied_spatial_force` input.
    """

    def __init__(self, plant: MultibodyPlant):
        super().__init__()
        parts = robot_in_plant(plant)
        model, torso = parts.model, parts.base
        context = plant.CreateDefaultContext()
        self._mass = float(plant.CalcTotalMass(context, [model]))
        X_WB = plant.EvalBodyPoseInWorld(context, torso)
        p_WCcm = plant.CalcCenterOfMassPositionInWorld(context)
        self._force = ExternallyAppliedSpatialForce()
        self._force.body_index = torso.index()
        self._force.p_BoBq_B = X_WB.inverse().multiply(p_WCcm)
        self.disturbance_input = self.DeclareVectorInputPort(
            name="disturbance_acceleration", size=3
        )
        self.applied_force_output = self.DeclareAbstractOutputPort(
            name="applied_spatial_force",
            alloc=lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            calc=self._calc_force,
            prerequisites_of_calc={self.all_input_ports_ticket()},
        )

    @property
    def mass(self) -> float:
        """m of F = m a_push [kg]."""
        return self._mass

    def _calc_force(self, context, output) -> None:
        a = self.disturbance_input.Eval(context)
        self._force.F_Bq_W = SpatialForce(np.zeros(3), self._mass * a)
        output.set_value([self._force])
