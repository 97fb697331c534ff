"""The MPC's state between control periods (`MpcState`: its stepping clock, the held
foothold, the last solution), the clock it reports (`StepClock`) and one solve's result
(`MpcSolution`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drake_locomotion.planning.plan import Plan


@dataclass(frozen=True)
class MpcState:
    """The MPC's stepping clock and memory between solves."""

    # Index of the step in progress (0 = the long-term plan's first step) [-].
    step: int = 0
    # The long-term step whose gait, durations and heading the step in progress takes
    # (`Mpc.progress_step`) [-].
    plan_step: int = 0
    # Sample within that step [-].
    sample_in_step: int = 0
    # Foothold of the step in progress once chosen, else None [m].
    foothold: np.ndarray | None = None
    # Foothold of the step before (the first step's length is measured from it) [m].
    previous_foothold: np.ndarray | None = None
    # `foothold` is where the robot's feet stand (measured, `MpcSystem`'s
    # measured_foothold input): fixed even in the step's first sample.
    foothold_measured: bool = False
    # The last successful solution, for the warm start and as a fallback.
    last: MpcSolution | None = None
    # The last iterate when it is newer than `last` (a real-time iterate that was not
    # applied), for the warm start only.
    iterate: MpcSolution | None = None
    # The last solve's quadratic-row multipliers, for the dual warm start: (its form's
    # row keys, (family, knot, ordinal) per row, `_quad_row_keys`; the values).
    last_duals: tuple | None = None
    # Failed solves in a row, and in all [-].
    consecutive_failures: int = 0
    total_failures: int = 0
    # Samples the step in progress is shorter (> 0) or longer (< 0) than its long-term
    # step, and the same for the next step, by the online timing adaptation
    # (scenario.MpcTiming, reactive/timing.py) [-].
    stance_cut: int = 0
    next_cut: int = 0
    # Samples the step in progress has been held on the plan's along-path phase
    # (scenario.MpcTakeoffPhase, reactive/timing.takeoff_hold; each is also one sample
    # of `stance_cut` < 0): its long-term phase is sample_in_step - held [-].
    held: int = 0
    # The last period's time [s], measured CoM velocity [m/s] and applied c̈ [m/s²],
    # or None; and the push estimate ê (scenario.MpcPushEstimate) [m/s²].
    measured: tuple | None = None
    push_estimate: np.ndarray | None = None
    # The QP the next solve's SQP starts from (hard, or the first QP with slacks when
    # the last solve's last QP was an elastic one that relaxed rows that are not soft
    # rows: `SqpSolver.solve`'s qp_mode).
    qp_mode: str = "hard"

    def replaced(self, **changes) -> MpcState:
        """`dataclasses.replace(self, **changes)` without its __init__ (5-6 µs a call,
        3 calls an MPC period): the fields copied, then `changes` set."""
        unknown = changes.keys() - self.__dataclass_fields__.keys()
        if unknown:
            raise TypeError(f"MpcState has no field(s) {', '.join(sorted(unknown))}")
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__)
        new.__dict__.update(changes)
        return new

    def __deepcopy__(self, memo):
        # Immutable: Drake clones abstract state with deepcopy at every update (a copy
        # of the duals and the last solution cost more than the MPC's own numbers).
        return self


@dataclass(frozen=True)
class StepClock:
    """Where the robot is in its stepping, at a solve (for viewers and controllers)."""

    # Step in progress and the sample within it [-].
    step: int
    sample_in_step: int
    # Stance and aerial samples of that step [-].
    stance_samples: int
    aerial_samples: int
    # Support kind and pair parity of the step ("diagonal", "same_side", "point"; 0/1).
    support: str
    parity: int
    # Heading of the step [rad].
    heading: float
    # Footholds of the step before, and of the next step as planned now, or None [m].
    previous_foothold: np.ndarray | None
    next_foothold: np.ndarray | None
    # Support kind of the step before and of the next step.
    previous_support: str
    next_support: str


@dataclass
class MpcSolution:
    """One MPC solve."""

    success: bool
    status: str
    # Wall time of this solve, including the update of the program [s].
    solve_time_s: float
    # c̈ to apply over [t, t + T) [m/s²].
    acceleration: np.ndarray
    # The predicted horizon, with absolute times [s].
    horizon: Plan
    # Foothold of the step in progress (None in flight) [m].
    current_foothold: np.ndarray | None
    in_stance: bool
    # Index of the step in progress [-].
    step: int
    # Global step index of the horizon's first step [-].
    first_step: int
    # Time of the solve [s].
    time: float = 0.0
    # Failed solves in a row, this one included [-].
    consecutive_failures: int = 0
    # The stepping clock at this solve.
    clock: StepClock | None = None

    def __deepcopy__(self, memo):
        # Not modified once `Mpc.solve` or `Mpc.failure` has returned it: sharing is safe.
        return self
