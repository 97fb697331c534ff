"""The whole-body controller's inputs (a mixin of `QuadrupedController`): the MPC
solution's horizon as a per-sample schedule (`control.horizon`, computed once per new
horizon), whether the optional inputs are connected, and the terrain height under a
point."""

from __future__ import annotations

from drake_locomotion.control.horizon import HorizonSchedule, horizon_schedule, schedule_lists
from drake_locomotion.reactive.mpc import MpcSolution


def _horizon_first_pair(solution: MpcSolution) -> int:
    """The pair parity of the first step of `solution`'s horizon, as the MPC planned it:
    from its stepping clock (the MPC's pairs alternate from the step the long-term plan
    starts at, `plan.metadata["from_step"]`, which after a re-plan need not be even),
    else from the run's step count (a plan played back)."""
    first = int(solution.first_step)
    clock = getattr(solution, "clock", None)
    if clock is None:
        return first % 2
    return (int(clock.parity) + first - int(clock.step)) % 2


class ControllerInputs:
    """Input methods of `QuadrupedController` (its caches, its terrain)."""

    # -- the horizon ------------------------------------------------------------------
    def _horizon_info(self, solution: MpcSolution) -> HorizonSchedule:
        if solution is self._info_solution:  # the same solution as at the last tick
            return self._info
        # The cache holds the horizon itself, so that identity cannot be reused.
        key = (solution.horizon, int(solution.first_step))
        if self._info is not None and key[0] is self._info_key[0] and key[1] == self._info_key[1]:
            self._info_solution = solution
            return self._info
        self._info = horizon_schedule(
            solution.horizon,
            _horizon_first_pair(solution),
            self._robot,
            self._terrain_height,
        )
        self._schedule_lists = schedule_lists(self._info, solution.horizon.step_of_sample)
        self._info_key = key
        self._info_solution = solution
        return self._info

    def _height_at(self, x: float, y: float) -> float:
        """f_terr(x, y) as a float [m] (flat ground: its height, without numpy)."""
        if self._flat:
            return self._flat_height
        return self._terrain_height(x, y)

    def _has_mpc(self, context) -> bool:
        if self._mpc_connected is None:
            self._mpc_connected = self.mpc_solution_input.HasValue(context)
        return self._mpc_connected

    def _has_desired_grf(self, context) -> bool:
        if self._grf_connected is None:
            self._grf_connected = self.desired_grf_input.HasValue(context)
        return self._grf_connected
