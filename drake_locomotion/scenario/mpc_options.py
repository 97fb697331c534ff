"""The scenario tree's MPC options (`mpc`: the reactive planner of the paper's Sec. 4 and
the options beyond it): kept apart from `tree.py` for its size; `tree.py` imports them,
so they are read like the rest."""

import typing
from dataclasses import dataclass, field

from drake_locomotion.scenario.sqp_options import Solver, SqpOptions


@dataclass
class MpcTiming:
    """Online timing adaptation (beyond the paper, issue 13 "Online"): at each control
    period the MPC also solves the horizons with the step in progress or the next step
    one sample shorter or longer than as timed now, and keeps the best (stepping earlier
    after a push), within these bounds per step (reactive/timing.py). Every horizon keeps
    the same number of samples, so their costs compare; they compare only between
    converged solves, so with timing set an sqp MPC in the real-time mode runs in the
    converged mode ({real_time: false, hessian: augmented, max_iterations: 5})."""

    # Most samples a step (in progress or next) may be shortened by, and lengthened by,
    # against its long-term step [-].
    max_shorten_samples: int = 2
    max_lengthen_samples: int = 2
    # An adapted horizon is kept only if its cost is below (1 - this) times the
    # unadapted one's [-] (the solves stop after a few iterations; small differences
    # are noise).
    min_improvement: float = 0.02
    # Price of each sample a step's stance differs from the long-term step's, added to
    # a candidate horizon's cost (reactive/timing.py, timing_score) [-].
    cut_cost: float = 0.01


@dataclass
class MpcTakeoffPhase:
    """The take-off on the plan's along-path phase (beyond the paper, whose stance
    durations are inputs; reactive/timing.takeoff_hold): a stance a flight follows
    (or one of the `lead_stances` stances before it) is held one sample longer per
    control period while the CoM's projection on the long-term path (the vector field's
    reference time tau) trails the MPC's clock by more than `min_lag`, at most
    `max_hold_samples` per stance and never in its last `push_samples` (the push-off),
    so that the push-off starts where the plan's does. The horizon, the reference's
    clock phase and the controller's contact schedule (read from the horizon) all take
    the held stance."""

    # Most samples one stance may be held (0: none) [-].
    max_hold_samples: int = 4
    # Stances before the one a flight follows that may be held too [-].
    lead_stances: int = 0
    # The stance's last samples (of the long-term step) that are never held [-].
    push_samples: int = 3
    # Lag of tau behind the clock's long-term time above which a sample is held [s].
    min_lag: float = 0.025
    # In a horizon with a flight, the MPC's terminal point (`Mpc.terminal_weight`) is
    # the plan's CoM one horizon after the clock's long-term time instead of after tau:
    # a pull along the path toward the clock (the time-tracking term; off: the pull is
    # across the path only).
    terminal_at_clock: bool = False


@dataclass
class MpcSupportLine:
    """The support-line strip of Eq. (13) in the MPC's horizon (the long-term plan keeps
    planning.problem.SUPPORT_LINE_HALF_WIDTH, half the foot radius)."""

    # Half-width of the strip on the horizon's first sample, the one the MPC applies now
    # [m]: the CoP may sit this far off the line between the two supporting feet. The
    # model's feet are spheres of radius 0.025 m (models/quadruped.urdf); the moment
    # about the line this leaves, m w (c̈_z + g) for one control period, goes into the
    # torso's angular momentum. A push across the line moves the CoM across it within
    # the sample, and with one constant c̈ per sample the narrow strip cannot be held
    # at both ends.
    current_sample_half_width: float = 0.025
    # Half-width of the strip on the horizon's later samples [m].
    half_width: float = 0.025
    # In a horizon with a flight, hold each stance sample's mean moment about the line
    # within `flight_mean_half_width` too (the feet are points: no moment about their
    # line at any instant; planning.constraints.add_support_line_eq13). Off: over 7
    # start offsets it does not keep jump_slope up longer beyond the runs' spread
    # (README, multibody section).
    point_feet_in_flights: bool = False
    # Half-width of that mean moment's strip [m].
    flight_mean_half_width: float = 0.0

    def mean_half_width(self) -> float | None:
        """planning.problem.ProblemSpec.flight_mean_half_width: `flight_mean_half_width`
        with `point_feet_in_flights`, else None [m]."""
        return float(self.flight_mean_half_width) if self.point_feet_in_flights else None


@dataclass
class MpcPushEstimate:
    """The MPC's estimate of a push (beyond the paper): a constant extra horizontal CoM
    acceleration ê, from what the last period's applied c̈ does not explain,
    ê ← ê + β ((ċ(t) - ċ(t - T)) / T - c̈_applied - ê), predicted to fade over the
    horizon, ê exp(-t / τ) (the dynamics rows alone; the contact rows stay on f/m).
    On the point-mass plant only: under `simulation.plant: multibody` the estimate is off
    (the controller's tracking error would be taken for a push)."""

    # Gain β of the estimate per control period [-]; 0 turns it off.
    gain: float = 1.0
    # Largest horizontal estimate, per axis [m/s²].
    max_acceleration: float = 3.0
    # Time constant τ over which the predicted push fades in the horizon [s]: a push
    # is not known to last; about one stance (0.5 s) is held for the step in progress
    # and the next one (0.25 s left 2x and 3x pushes of 2-3 steps falling, a push held
    # over the whole horizon made it infeasible; push_levels sweep, 2026-12-16).
    fade_time: float = 0.5


@dataclass
class Mpc:
    """The receding-horizon program of Sec. 4."""

    # Horizon length in steps [-] (the paper: 3).
    horizon_steps: int = 3
    # The MPC's own solver; same names as the long-term solver. Its sqp default is the
    # real-time iteration: up to 6 full SQP steps per control period (most periods
    # take one), stopping at the first iterate whose applied sample's rows hold within
    # real_time_tolerance, on the convex-by-construction projected Hessian, the
    # iterate carried into the next period. The converged mode is
    # {sqp: {real_time: false, hessian: augmented, max_iterations: 5}}. The far soft
    # rows (slack above 0.1 m²) are screened out of the regular QP (`far_rows`).
    # Where a horizon cannot hold its rows (a hard push), the elastic QP's first
    # iterate whose first stage holds is applied and carried into the next period
    # with a proximal weight of 1 (`real_time_elastic_carry`,
    # `real_time_elastic_proximal`; not on a horizon with a flight); a QP that prices
    # a row at 0.1 of the ℓ1 price starts the next at its slacks
    # (`real_time_elastic_predict`), an elastic QP that relaxed nothing is the regular
    # step (`real_time_elastic_exit_step`), and the elastic QPs' solvers are set up at
    # the prebuild (`prebuild_elastic`); the solve after a failed period runs without
    # those four (`real_time_elastic_carry_after_failure`: false). Round 20:
    # push_recovery_3x's p99 40 -> 9 ms.
    solver: Solver = field(
        default_factory=lambda: Solver(
            sqp=SqpOptions(
                max_iterations=6,
                tolerance=1e-4,
                real_time=True,
                hessian="projected",
                far_row_margin=0.1,
                real_time_elastic_carry=1,
                real_time_elastic_proximal=1.0,
                real_time_elastic_predict=0.1,
                real_time_elastic_exit_step=True,
                prebuild_elastic=True,
                real_time_elastic_carry_after_failure=False,
            )
        )
    )
    # Consecutive failed solves after which the robot halts and re-plans [-]; the
    # fallback follows the last solution for at most this many periods, then brakes.
    max_consecutive_failures: int = 3
    # A solve stopped at its iteration limit is applied only if no row, equality or
    # inequality (contact, friction, CoP box, leg, obstacles), is violated by more than
    # this [-] (in each row's own units); otherwise the period falls back and counts as
    # failed.
    accept_violation: float = 1e-3
    # Weight of the terminal pull toward the long-term path one horizon ahead [1/(m²)]
    # (beyond the paper: closes the along-path gap the vector field leaves open).
    terminal_weight: float = 2.0
    # Long-term re-plans (successful or failed) a run may make; past them the robot
    # stays halted and the run ends, saying so, instead of re-planning without end [-].
    max_replans: int = 5
    # A halted robot that is still moving faster than simulation.stop_speed this long
    # after the halt cannot be stopped: the run ends [s].
    halt_timeout: float = 5.0
    # A halted robot still faster than simulation.stop_speed this long after the halt
    # is re-planned from its measured state anyway (the paper's rule: halt, then
    # re-plan from the current state) [s]; None: the re-plan waits until it is slower
    # than stop_speed. (Under full physics in step_transition
    # the halted robot never slowed below stop_speed between its flights.)
    replan_moving_after: typing.Optional[float] = None  # noqa: UP045
    # A halted robot whose step in progress has a flight after its stance cannot stop
    # (the gait's flights go on while halted): re-plan it at its next touchdown, in the
    # first samples of a stance, whatever its speed (a plan starts in stance, and from a
    # CoM that has landed it can absorb the lag; from a rising or flying one it cannot).
    replan_at_landing: bool = False
    # Eq. 10's rows (step length in the heading frame) elastic in the MPC: when the
    # measured state puts them out of reach (a lateral push or drift faster than the
    # lateral box lets the footholds follow), the QP relaxes them alone, ℓ1-priced at
    # solver.sqp.elastic_weight, and that iterate is applied (Eq. 9's leg length, the
    # reach, stays hard). Off: the period fails and falls back. Under full physics the
    # wider steps collapse the legs (push_recovery_2x and duck_under fall, 4-9 failed
    # periods instead of 9-22; docs/notes/full_physics.md, round 12).
    soft_step_length: bool = False
    # A real-time period whose regular QP was infeasible (the SQP went elastic) and that
    # stopped at its iteration limit is applied when its last iterate passes the SQP's
    # real-time test with Eq. 10's rows (step length in the heading frame) left out: the
    # elastic solution takes the wider step that a lateral drift beyond the box needs,
    # only when the measured state leaves no step within the box (Eq. 9's reach and
    # every other row as for any applied iterate). Off: the period fails and falls back.
    # On by default since round 17: it acts only where a period would fail (the point
    # mass and 14 of the 18 multibody rows are bit for bit as without it); the 3x push
    # sweep reaches 9 of 9 phases (null 8 of 9) against 6 and 5 without it.
    accept_elastic_step_length: bool = True
    # Weight of the lateral capture term at the horizon's end [1/m²]: the lateral
    # divergent component of motion ξ = c + ċ/ω against the last foothold
    # (planning/costs.add_capture_cost_eq4), so that a horizon stops a sideways drift
    # instead of planning it on; 0: off (the paper's program).
    capture_weight: float = 0.0
    # Dead band of that term [m]: only the part of |e_lᵀ(ξ_N - p_S)| beyond it is
    # penalized (one slack per horizon), so that offsets the next step can still catch
    # (about robot.step_lateral_max) leave the horizon as it is; 0: the whole offset.
    capture_dead_band: float = 0.0
    # Online timing adaptation of the step in progress, or None for the plan's timing.
    # (typing.Optional: _check_node and yaml_load_typed read typing.Union.)
    timing: typing.Optional[MpcTiming] = None  # noqa: UP045
    # The take-off held on the plan's along-path phase, or None for the clock's.
    takeoff_phase: typing.Optional[MpcTakeoffPhase] = None  # noqa: UP045
    # The support-line strip in the horizon (Eq. 13).
    support_line: MpcSupportLine = field(default_factory=MpcSupportLine)
    # The push estimate in the horizon's dynamics.
    push_estimate: MpcPushEstimate = field(default_factory=MpcPushEstimate)
    # The warm start's foothold of the horizon's last step when the last horizon ended
    # in that step too: its own (true), or the long-term plan's, offset to the measured
    # CoM (false). True halves point-mass big_push's slow periods (the plan's foothold
    # was 0.78 m off the iterate's after the push: 3-4 SQP iterations per period), but
    # multibody push_recovery_3x then reached at 1 of 5 push phases against 3.
    keep_last_foothold: bool = False
    # With keep_last_foothold false: the plan's foothold moves the warm start's from
    # the iterate's by at most this in x-y per period (None: all the way) [m].
    reseed_last_foothold_within: typing.Optional[float] = None  # noqa: UP045
    # With keep_last_foothold false, when the plan's foothold (offset to the measured
    # CoM) is more than this from the iterate's in x-y [m]: a second guess from the
    # plan, its foothold placed about the CoM the reference velocity predicts at that
    # step, and the one of the two nearer the iterate's is taken
    # (`reactive/warm_footholds`); None: the first guess only. At 0.3 point-mass
    # big_push takes 1.25 -> 1.03 QPs per solve (its 0.7-0.8 m gap becomes 2-5 cm,
    # CPU p99 14 -> 7 ms); off because under full physics push_recovery_2x then gives
    # up and push_shift_bench's 2x/3x runs fall at 4 of 10 phases against 1.
    reseed_at_predicted_com: typing.Optional[float] = None  # noqa: UP045
    # While the MPC halts (the vector field's halt: zero desired velocity, the terminal
    # pull at the measured CoM), the warm start's footholds that come from the plan (the
    # horizon's last step, re-seeded, and any step entering the horizon) are the plan's
    # footholds placed about the CoM the horizon's reference predicts at each step's
    # middle (`warm_footholds.foothold_at_predicted_com`), not offset to the measured CoM
    # at the reference time: the plan's speed from there on is not the halting horizon's.
    # Point-mass big_push 1.25 -> 1.01 QPs per solve (CPU p99 13 -> 4 ms), the rest bit
    # for bit; off because push_shift_bench then reaches 5 of 10 with 4 falls (main 6, 1).
    halt_foothold_at_com: bool = False
    # In a horizon with a flight (walking horizons are left as they are): the last
    # step's foothold as keep_last_foothold (not on a step terrain: there point-mass
    # step_transition then repeats a flying step, 146 periods against 133), the c̈ of
    # the samples past the last horizon's end by phase, and the multipliers of the rows
    # at knots it did not reach from its rows at the same knot (`reactive/flight_guess`).
    # Point-mass jump_slope 1.30 -> 1.05 QPs per solve (the landing entering the end).
    flight_warm_start: bool = False
    # In a horizon with a flight (walking horizons are left as they are): PIQP's KKT
    # solver with the inequality rows condensed (as the programs with obstacle rows
    # take it). The same QP; point-mass jump_slope's flight QPs about 6 % faster in
    # PIQP, its steps within PIQP's tolerance of the plain solver's (round 17).
    flight_condensed_kkt: bool = False
    # halt_foothold_at_com's guess only in halting periods whose warm start shifts a
    # halting solution (a halt's second period on); the first keeps the default guess,
    # so the applied sample there is main's. Point-mass big_push: CPU p99 13.7 -> 6.6 ms,
    # applied c̈ within 0.06 m/s² of main's (halt_foothold_at_com: 0.41).
    halt_foothold_at_com_after_first: bool = False
    # halt_foothold_at_com_after_first's guess only while the halt's solves are applied:
    # the warm start shifts the last period's own applied halting solution (no failed
    # period, no carried iterate since); after a failed period the default guess again.
    # The default since round 19: point-mass big_push CPU p99 12.7-13.3 -> 4.3-4.9 ms
    # (1.247 -> 1.006 QPs per solve), the 3x and 2x push phases 9 of 9 each, the
    # full-physics table's rows as before (docs/notes/speed.md, helper halt19).
    halt_foothold_at_com_after_applied: bool = True
    # The warm start's foothold of the horizon's last step, when the plan gives it
    # (a step entering the horizon, or the last one re-seeded): the plan's foothold at
    # the middle of the whole step (its layout's stance), not of the part the horizon
    # holds (false). A step entering with one sample has its middle half a sample in,
    # which the reference time's lag puts in the plan's step before: the guess then
    # repeats the previous foothold (point-mass obstacle_dead_ahead: 0.2-0.25 m off
    # the solved one, a foot of the pair inside the obstacle, the hard QP infeasible).
    # Horizons with a flight keep the horizon's middle (with them multibody jump_slope
    # fell), and so do programs without a vertical cylinder, where the repeated
    # foothold costs SQP iterations only (round 15: on the push sweep it flipped 3x runs).
    # On by default since round 17: round 16's one loss with it (multibody
    # obstacle_target gave up 2.6 m short: every re-plan from its halt beside the post
    # was infeasible at the first knot) was the re-plan's heading, fixed
    # (`problem.start_clear_heading_eq16`); over 14 start shifts of obstacle_target and
    # obstacle_dead_ahead it reaches all, and point-mass obstacle_dead_ahead's p99
    # meets 10 ms.
    last_step_guess_full_middle: bool = True
    # On a step terrain, each guessed foothold of the horizon moved onto the terrain
    # pieces (below / above the edge, per foot) of the long-term plan's same step when
    # Eq. 10's step box reaches them (`step_guess.plan_pieces_guess`); off: the warm
    # start's own pieces (a pair that straddled the edge once is guessed straddling).
    step_pieces_from_plan: bool = False
    # In the stance right after a planned flight, Eq. (8)'s lower CoM height above the
    # foothold relaxed to what the measured landing can keep, as Eq. (9)'s r_low is
    # (`step_guess.first_stance_height_min`); off: robot.com_height_min there too.
    landing_height_min: bool = False
    # Eq. (8)'s h_min less the stopping distance v_z² / (2 a_max) of the long-term plan's
    # touchdown on every stance that begins with a touchdown the horizon predicts (after
    # one of its flights; `landing.predicted_landing_height_mins`); off: com_height_min.
    predicted_landing_height_min: bool = False
    # SQP iterations at most in a landing's first periods (the stance after a planned
    # flight, its foothold measured, `landing.landing_solver`), or None for the solver's.
    landing_sqp_iterations: typing.Optional[int] = None  # noqa: UP045
    # In a horizon with a flight, each foothold the warm start takes from the long-term
    # plan is the plan's foothold of the same step (offset to the measured CoM), not the
    # one in use at the reference time of the step's middle, which a reference lagging
    # behind the clock puts in the flight before it, on the step before
    # (`warm_footholds.plan_foothold_of_step`); off: the reference time's.
    guess_foothold_of_step: bool = False
    # In a horizon with a flight, the first step after the flight is guessed on the
    # long-term plan's foothold of that step (offset to the measured CoM, as
    # `guess_foothold_of_step` takes it), even when the shifted solution covers it:
    # the take-off periods re-seed the landing's foothold from the plan instead of
    # keeping the solves' own (`warm_footholds.plan_foothold_of_step`); off: the
    # solution's.
    guess_step_after_flight_from_plan: bool = False
    # A failed real-time period of a horizon with a flight whose QPs were elastic
    # leaves its last iterate as the next period's warm start (not applied), as a
    # failed period without elastic QPs does; off: the last applied solution.
    flight_elastic_iterate_warm_start: bool = False
    # A horizon with a flight keeps the solver's `real_time_elastic_carry` (an elastic
    # iterate whose first stage holds is applied); off: a flight horizon carries none.
    flight_elastic_carry: bool = False
