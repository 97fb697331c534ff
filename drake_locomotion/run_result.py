"""The record of a closed-loop run (`simulation.run`) and the keys of its summary."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from drake_locomotion.planning.plan import Plan

# Keys of the run summary (apps/simulate.py --summary_json).
SUMMARY_KEYS = (
    "steps_planned",
    "steps_taken",
    "final_position_error",
    "max_deviation",
    "replans",
    "replan_failures",
    "mpc_failures",
    "mpc_within_tolerance",
    "mpc_solve_time_median_s",
    "mpc_solve_time_p95_s",
    "mpc_solve_time_max_s",
    "realtime_factor",
    "success",
    "smallest_obstacle_clearance",
    "time_shift_s",
    "termination",
)
# Keys a multibody run's summary adds to SUMMARY_KEYS.
MULTIBODY_SUMMARY_KEYS = ("fell", "max_roll_pitch_deg", "max_torque_ratio")


@dataclass
class RunResult:
    """A closed-loop run: logs at the control period and the summary figures."""

    # Log times (M,) [s]; CoM position and velocity (M, 3) [m, m/s]; push acceleration
    # (M, 3) [m/s²]; signed deviation ε (M,) [m].
    times: np.ndarray
    com_position: np.ndarray
    com_velocity: np.ndarray
    disturbance: np.ndarray
    deviation: np.ndarray
    # A push acts (M,), and its sign along the start->target direction (M,) in {+1, -1,
    # 0} (for a push across it, the sign of its largest component).
    push_active: np.ndarray
    push_sign: np.ndarray
    # Footholds the MPC used, one per step taken in stance (K, 3) [m].
    footholds: np.ndarray
    # Per log sample, the index into `footholds` of the supporting foothold, -1 aerial.
    support: np.ndarray
    # The long-term plan the run started with, and the one tracked at the end.
    long_term: Plan
    final_plan: Plan
    # Simulated times of halts and of successful long-term re-plans [s].
    halt_times: list
    replan_times: list
    # The pushes resolved to (t0, t1, acceleration) [s, s, m/s²].
    push_windows: list
    steps_planned: int
    steps_taken: int
    # |c_xy - target| at the end [m]; largest |ε| [m].
    final_position_error: float
    max_deviation: float
    replans: int
    replan_failures: int
    # MPC periods that applied a fallback (the last solution shifted, or the schedule-
    # respecting brake), and periods that applied a solution accepted within
    # mpc.accept_violation rather than converged [-].
    mpc_failures: int
    mpc_within_tolerance: int
    mpc_solve_time_median_s: float
    mpc_solve_time_p95_s: float
    mpc_solve_time_max_s: float
    # Simulated time over wall time of the simulation [-].
    realtime_factor: float
    # Target reached within simulation.target_tolerance and stopped before time_limit.
    success: bool
    sim_time_s: float
    wall_time_s: float
    # Smallest margin |q - P| - (r_obs + r_sec) of the logged CoM and the footholds over
    # every obstacle, known to the planner or not (None without obstacles) [m].
    smallest_obstacle_clearance: float | None = None
    # How much later than the long-term plan the run ended: sim time minus the plan's
    # duration [s] (the paper saw about 2 s under its pushes).
    time_shift_s: float = 0.0
    termination: str = ""
    solve_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    # point_mass or multibody (simulation.plant of the run).
    plant: str = "point_mass"
    # The distance to the target that counted as reached [m] (multibody runs:
    # max(simulation.target_tolerance, MULTIBODY_TARGET_TOLERANCE)).
    target_tolerance: float = 0.0
    # Multibody runs only (zero / False / None for the point mass):
    # the run stopped because the robot fell (see `simulation.run`);
    fell: bool = False
    # largest |roll| or |pitch| of the torso over the run [deg];
    max_roll_pitch_deg: float = 0.0
    # largest |τ_i| / effort limit_i over the actuators and the run (the controller
    # clips at 1.0) [-], the joint where it occurred and that torque [N·m];
    max_torque_ratio: float = 0.0
    max_torque_joint: str = ""
    max_torque_nm: float = 0.0
    # lowest torso height above the terrain beneath it [m];
    min_torso_height: float | None = None
    # smallest gap between a foot sphere (any foot, stance or swing) and an obstacle
    # cylinder's surface (r_obs, no security radius) over the run, ≤ 0 when a foot
    # touched it [m] (None without obstacles), and when a foot first touched one [s]
    # (None: never).
    min_foot_obstacle_gap: float | None = None
    foot_obstacle_contact_time_s: float | None = None
    # The same for the whole robot (`body_clearance`: torso, hips, thighs, shanks and
    # feet from their drawn geometry; the model's only collision geometry is the feet,
    # so a body inside a cylinder passes through it): the smallest gap [m] (None without
    # obstacles), the body it was on, and when a body first entered a cylinder [s].
    min_body_obstacle_gap: float | None = None
    min_body_obstacle_gap_body: str = ""
    body_obstacle_contact_time_s: float | None = None
    # Every flight of the run, all four feet off the ground for at least
    # FLIGHT_MIN_DURATION (`simulation.flight_record`): take-off and touchdown times [s],
    # the CoM velocity at take-off [m/s], the point-mass CoM's highest point above the
    # terrain beneath it [m].
    flights: list = field(default_factory=list)

    def summary(self) -> dict:
        """The figures of `SUMMARY_KEYS`, and for a multibody run those of
        `MULTIBODY_SUMMARY_KEYS` after them."""
        keys = SUMMARY_KEYS + (MULTIBODY_SUMMARY_KEYS if self.plant == "multibody" else ())
        summary = {key: getattr(self, key) for key in keys}
        if self.min_body_obstacle_gap is not None:
            summary["min_body_obstacle_gap"] = self.min_body_obstacle_gap
            summary["min_body_obstacle_gap_body"] = self.min_body_obstacle_gap_body
        return summary


def push_sign(acceleration: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Per row, sign(a · direction), or the sign of the largest component of a push
    perpendicular to it; 0 without a push."""
    along = acceleration[:, :2] @ direction
    largest = acceleration[np.arange(len(acceleration)), np.argmax(np.abs(acceleration), axis=1)]
    sign = np.where(np.abs(along) > 1e-12, np.sign(along), np.sign(largest))
    return sign.astype(int)
