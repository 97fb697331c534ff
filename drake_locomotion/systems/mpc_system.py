"""The receding-horizon MPC of the paper's Sec. 4 as a LeafSystem.

At every control period T = mpc.dt (at initialization, t = 0, then by a periodic event
from t = T), an unrestricted update reads the measured `com_state` and the vector
field's `guidance`, calls `Mpc.reset` if the long-term plan changed (a re-plan bumps
`guidance.plan_version`; the MPC's stepping clock restarts with the new plan, in the
stance in progress when the new plan starts on the same pair: `Mpc.carried_state`), solves,
and stores the MPC's state and solution.
The `force` output is the ground reaction force of Eq. (1) for the stored solution's
acceleration, held over [t, t + T):

    f = m (c̈ - g),   g = (0, 0, -9.81) m/s²

A solve that raises is survived: it counts as a failure, the MPC's state keeps its
clock, and the acceleration is the last solution's prediction at t (the long-term
plan's at the reference time before any solution). A solve that reports failure brings
its own fallback (`Mpc.solve`). Note that the `Mpc` object itself is a cache of
programs and warm starts outside the Context: a simulation is repeatable only from the
start.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from drake_locomotion.point_mass import grf_eq1
from drake_locomotion.reactive.mpc import Mpc, MpcSolution


@dataclass(frozen=True, eq=False)
class MpcStats:
    """What the MPC did so far (immutable; replaced at each update)."""

    # Wall time of every solve [s].
    solve_times: tuple = ()
    # Failed solves (reported or raised) and the simulated times they happened at [s].
    failures: int = 0
    failure_times: tuple = ()
    # Applied solutions that stopped at their iteration limit with every row within
    # mpc.accept_violation (but not within the solver's own tolerance) [-].
    within_tolerance: int = 0
    # Footholds used, one (x, y, z) [m] per step taken in stance, in order.
    footholds: tuple = ()
    # (plan_version, step) of the last foothold, to tell a new step from the same one.
    foothold_key: tuple | None = None
    # The long-term plan version the MPC tracks [-].
    plan_version: int = 0
    # Per update: (t [s], index into `footholds` or -1 when aerial).
    support_trace: tuple = ()

    def __deepcopy__(self, memo):
        # Immutable: Drake clones abstract values with deepcopy; sharing is safe.
        return self


class MpcSystem(LeafSystem):
    """Solves the MPC every `mpc.dt` and outputs the GRF (see the module docstring).

    Input ports:
        com_state (6): measured CoM position and velocity (c, ċ) [m, m/s].
        guidance (abstract `Guidance`): the vector field's output.
        measured_foothold (6): optional, (valid, step, x, y, z, airborne) of the step
            the robot stands on (`QuadrupedController`). Valid for the MPC's current
            step, it replaces the MPC's own foothold of that step (fixed from then on,
            Eq. 11), so the horizon starts from where the feet are; valid for the next
            step while the clock is in a flight (an early touchdown), the clock moves to
            that step (`Mpc.touchdown`); airborne = 1 in the last stance sample before
            a flight (an early take-off), the clock moves to the flight (`Mpc.takeoff`)
            [-, -, m, m, m, -].
    Output ports:
        force (3): f = m (c̈ - g) [N], from the stored solution.
        mpc_solution (abstract `MpcSolution`; None only before initialization).
    """

    def __init__(self, mpc: Mpc, mass: float) -> None:
        super().__init__()
        self._mpc = mpc
        self._mass = float(mass)
        self.com_state_input = self.DeclareVectorInputPort(name="com_state", size=6)
        self.guidance_input = self.DeclareAbstractInputPort(
            name="guidance", model_value=AbstractValue.Make(object())
        )
        self.measured_foothold_input = self.DeclareVectorInputPort(name="measured_foothold", size=6)
        self._mpc_state = self.DeclareAbstractState(AbstractValue.Make(mpc.initial_state()))
        self._solution = self.DeclareAbstractState(AbstractValue.Make(None))
        self._stats = self.DeclareAbstractState(AbstractValue.Make(MpcStats()))
        self.force_output = self.DeclareVectorOutputPort(
            name="force",
            size=3,
            calc=self._calc_force,
            prerequisites_of_calc={self.abstract_state_ticket(self._solution)},
        )
        self.mpc_solution_output = self.DeclareStateOutputPort(
            name="mpc_solution", state_index=self._solution
        )
        # The first solve at initialization (so that `mpc_solution` is valid before any
        # other system's update at t = 0), then one every period from t = T.
        self.DeclareInitializationUnrestrictedUpdateEvent(update=self._update)
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            period_sec=mpc.dt, offset_sec=mpc.dt, update=self._update
        )

    @property
    def mpc(self) -> Mpc:
        return self._mpc

    def release(self) -> None:
        """Drops this system's Mpc and its horizon structures (about 1 GB for
        step_transition's 314). pydrake keeps a Python LeafSystem alive after its Diagram
        and Simulator are gone (its event callbacks are bound methods, a reference cycle
        through C++ that Python's garbage collector does not see), so a process that
        runs many simulations (a sweep's worker, the test suite) would otherwise keep
        every run's Mpc. `simulation.run` calls this once the run's result is
        collected; the system cannot update after it."""
        self._mpc = None

    def get_stats(self, context) -> MpcStats:
        return context.get_abstract_state(self._stats).get_value()

    def get_solution(self, context) -> MpcSolution | None:
        return context.get_abstract_state(self._solution).get_value()

    def get_mpc_state(self, context):
        return context.get_abstract_state(self._mpc_state).get_value()

    def _calc_force(self, context, output) -> None:
        solution = self.get_solution(context)
        acceleration = np.zeros(3) if solution is None else solution.acceleration
        output.SetFromVector(grf_eq1(self._mass, acceleration))

    def _measured_contact(self, mpc_state, measured):
        """The MPC's state corrected by the feet's measured contact (the
        measured_foothold input): the foothold of the step in stance, an early
        touchdown on the next step, an early take-off."""
        step = int(round(measured[1]))
        if measured[0] > 0.5 and step == mpc_state.step:
            return replace(
                mpc_state, foothold=np.array(measured[2:5], dtype=float), foothold_measured=True
            )
        if measured[0] > 0.5 and step == mpc_state.step + 1:
            return self._mpc.touchdown(mpc_state, np.array(measured[2:5], dtype=float))
        if measured[5] > 0.5:
            return self._mpc.takeoff(mpc_state)
        return mpc_state

    def _update(self, context, state) -> None:
        t = context.get_time()
        x = self.com_state_input.Eval(context)
        guidance = self.guidance_input.Eval(context)
        mpc_state = self.get_mpc_state(context)
        stats = self.get_stats(context)
        if guidance.plan_version != stats.plan_version:
            stance = self._mpc.stance_of(mpc_state)
            self._mpc.reset(guidance.plan)
            mpc_state = self._mpc.carried_state(mpc_state, stance)
            if guidance.plan.metadata.get("stance_from_landing") and mpc_state.foothold is not None:
                # Re-planned from the stance just landed, on its foothold: the new plan's
                # first stance starts now (VectorFieldSystem._replan).
                mpc_state = replace(mpc_state, sample_in_step=0)
            stats = replace(stats, plan_version=guidance.plan_version)
        if self.measured_foothold_input.HasValue(context):
            mpc_state = self._measured_contact(
                mpc_state, self.measured_foothold_input.Eval(context)
            )
        t0 = time.perf_counter()
        try:
            new_state, solution = self._mpc.solve_adapting_timing(
                mpc_state,
                x[:3].copy(),
                x[3:].copy(),
                guidance.desired_velocity,
                guidance.reference_time,
                t=t,
                halt=guidance.mode == "halt",
            )
        except Exception as e:  # noqa: BLE001 - any solver crash is survived and counted
            new_state, solution = self._mpc.failure(
                mpc_state,
                f"exception: {type(e).__name__}: {e}",
                time.perf_counter() - t0,
                guidance.reference_time,
                t,
                com_velocity=x[3:].copy(),
                com_position=x[:3].copy(),
            )
        stats = _record(stats, solution, t)
        state.get_mutable_abstract_state(self._mpc_state).set_value(new_state)
        state.get_mutable_abstract_state(self._solution).set_value(solution)
        state.get_mutable_abstract_state(self._stats).set_value(stats)


def _record(stats: MpcStats, solution: MpcSolution, t: float) -> MpcStats:
    """`stats` with one more solve: its time, failure, and the foothold it stands on."""
    footholds, key = stats.footholds, stats.foothold_key
    index = -1
    foothold = solution.current_foothold
    if solution.in_stance and foothold is not None:
        new_key = (stats.plan_version, int(solution.step))
        point = tuple(float(v) for v in foothold)
        footholds = footholds[:-1] + (point,) if new_key == key else (*footholds, point)
        key = new_key
        index = len(footholds) - 1
    return replace(
        stats,
        solve_times=(*stats.solve_times, float(solution.solve_time_s)),
        failures=stats.failures + int(not solution.success),
        within_tolerance=stats.within_tolerance
        + int(solution.success and solution.status.startswith("within accept_violation")),
        failure_times=stats.failure_times if solution.success else (*stats.failure_times, t),
        footholds=footholds,
        foothold_key=key,
        support_trace=(*stats.support_trace, (t, index)),
    )
