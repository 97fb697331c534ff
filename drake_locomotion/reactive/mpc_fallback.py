"""What the MPC applies when a control period's solve fails (a mixin of `Mpc`): the last
solution followed for a bounded number of periods, then braking."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.reactive.mpc_state import MpcSolution, MpcState


class FallbackControl:
    """Fallback methods of `Mpc`."""

    def _fallback(
        self,
        state: MpcState,
        status: str,
        elapsed: float,
        tau: float,
        t: float,
        com_velocity=None,
        com_position=None,
    ) -> MpcSolution:
        """Keep following the last solution, shifted to now, for at most
        `mpc.max_consecutive_failures` periods in a row (an open-loop plan made from a
        state the robot has left is not followed further); without one, or after
        them, brake."""
        last = state.last
        fresh = state.consecutive_failures < self.scenario.mpc.max_consecutive_failures
        if last is not None and t < last.horizon.times[-1] and fresh:
            acceleration = last.horizon.sample(t)[2]
            horizon = last.horizon
            k = int(
                np.clip(np.floor((t - horizon.times[0]) / horizon.dt), 0, horizon.num_samples - 1)
            )
            in_stance = bool(horizon.step_of_sample[k] >= 0)
        else:
            # Nothing to follow. The contact schedule still holds: in flight no force
            # (c̈ = g); in stance brake the CoM within the friction pyramid and bring it
            # back to the nominal height.
            n_st, _n_ae, *_ = self._step_layout(state.step, state.plan_step)
            in_stance = state.sample_in_step < n_st - state.stance_cut
            acceleration = (
                self._braking_acceleration(com_velocity, com_position)
                if in_stance
                else GRAVITY.copy()
            )
            horizon = last.horizon if last is not None else self.plan
        return MpcSolution(
            success=False,
            status=status,
            solve_time_s=elapsed,
            acceleration=np.asarray(acceleration, dtype=float),
            horizon=horizon,
            current_foothold=state.foothold,
            in_stance=in_stance,
            step=state.step,
            first_step=last.first_step if last is not None else state.step,
            time=t,
            # The last solution's clock, at the sample of now (its own is stale).
            clock=replace(last.clock, sample_in_step=state.sample_in_step)
            if last is not None and last.clock is not None and last.clock.step == state.step
            else self._clock(state, None),
        )

    def _braking_acceleration(self, com_velocity, com_position=None) -> np.ndarray:
        """The brake [m/s²]: vertically a critically damped pull (2 rad/s) to the nominal
        height over the ground, within ±g/2, when the position is known (else no vertical
        acceleration); horizontally -2 ċ_xy within half the friction pyramid of that
        normal force. Zero without a measured velocity."""
        if com_velocity is None:
            return np.zeros(3)
        g = float(-GRAVITY[2])
        v = np.asarray(com_velocity, dtype=float)
        a = np.zeros(3)
        if com_position is not None:
            c = np.asarray(com_position, dtype=float)
            ground = float(self.terrain.height(c[0], c[1]))
            height_error = c[2] - ground - self.scenario.robot.nominal_com_height
            a[2] = np.clip(-4.0 * height_error - 4.0 * v[2], -0.5 * g, 0.5 * g)
        limit = 0.5 * (self.scenario.robot.friction_coefficient or 0.5) * (a[2] + g)
        a[:2] = np.clip(-2.0 * v[:2], -limit, limit)
        return a
