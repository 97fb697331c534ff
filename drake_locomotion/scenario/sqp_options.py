"""The scenario tree's solver nodes (`solver`, `mpc.solver`) and their SQP options
(`solver.sqp`, `mpc.solver.sqp`), kept apart from `tree.py` for their size; `tree.py`
imports them, so they are read like the rest."""

import typing
from dataclasses import dataclass, field


@dataclass
class SqpOptions:
    """Options of this package's SQP (`planning/sqp.py`): exact-curvature sequential
    quadratic programming on a sparse QP solver kept alive between iterations."""

    # Largest number of SQP iterations per solve [-].
    max_iterations: int = 60
    # Converged when the undamped QP step's infinity norm is below this, relative to
    # 1 + ||z||∞ [-] ...
    tolerance: float = 1e-6
    # ... or when the scaled KKT residual (stationarity and complementarity) is below
    # this [-] ...
    kkt_tolerance: float = 1e-6
    # ... and, in both cases, every row is violated by at most this [-].
    feasibility_tolerance: float = 1e-7
    # QP solver: piqp (sparse proximal interior point, warm-started) or clarabel
    # (interior point); the other one is the retry when a QP fails numerically.
    qp_solver: str = "piqp"
    # Tolerance handed to the QP solver (PIQP's eps_abs and eps_rel, Clarabel's gap and
    # feasibility tolerances) [-].
    qp_tolerance: float = 1e-8
    # Diagonal regularization δ of the QP Hessian [-].
    regularization: float = 1e-6
    # Constraint curvature in the QP: augmented (exact Lagrangian Hessian, made convex
    # by σ JᵀJ on the equality rows and checked, falling back to projected), projected
    # (PSD part of each row's term) or gauss_newton (the cost's Hessian alone).
    hessian: str = "augmented"
    # σ of the augmented Hessian [-].
    augmentation: float = 100.0
    # When a QP's linearized rows are infeasible, it is solved again in elastic mode:
    # the inequality rows get slacks at this ℓ1 price, the equality rows stay hard [-].
    elastic_weight: float = 1e4
    # Real-time iteration: up to max_iterations full steps from the warm start, stopping
    # at the first iterate whose rows hold within real_time_tolerance (no convergence
    # test); when the caller names the applied first stage (the MPC: its first
    # sample), only that stage's rows, and the rest within real_time_horizon_tolerance.
    real_time: bool = False
    # Largest row violation a real-time iterate may have to be accepted (the first
    # stage's rows, or every row) [-].
    real_time_tolerance: float = 1e-3
    # Largest row violation of the rows past the first stage of an accepted real-time
    # iterate (a bound on the prediction's residual, which later periods reduce) [-].
    real_time_horizon_tolerance: float = 0.1
    # ... except on the rows a caller names as defining lifted variables
    # (`SqpSolver.set_lifted_rows`: the MPC's moment definitions μ = (c - p) × (c̈ - g),
    # whose residual after a full step is the linearization error Δr × Δc̈, of order
    # 1 m²/s² after a push), held within this past the first stage [-]. 0.3 cut the
    # point-mass p99 of big_push from 14.7 to 7.9 ms, but push_levels then reached 71/72
    # and multibody obstacle_dead_ahead came 1.5 cm into an obstacle's security radius:
    # the default is real_time_horizon_tolerance's.
    real_time_lifted_tolerance: float = 0.1
    # Real-time mode: once an elastic QP relaxed rows that are not soft rows, start the
    # next QPs of the solve, and of the caller's next solve (the MPC's next period), at
    # the first QP with slacks instead of proving the hard one infeasible again; one
    # that relaxes nothing is followed by the hard QP, whose step is taken. Cuts
    # point-mass push_recovery_3x's p99 from 128 to 46 ms. Under full physics
    # push_recovery_2x reaches or falls with the push's phase, with it and without it
    # alike (benchmarks/push_shift_bench.py): a flip, not a worse control. The MPC
    # leaves it off in horizons with a flight (the jumps fall earlier with it).
    elastic_start: bool = True
    # Real-time mode: an iterate right after a step whose QP relaxed soft rows only (the
    # soft QP, `SqpSolver.set_soft_rows`: the MPC's obstacle rows) may be accepted by the
    # real-time test, the relaxed rows within real_time_horizon_tolerance; after any other
    # elastic step the iterations go on. Off: with it and real_time_lifted_tolerance 0.3
    # the point-mass obstacle_dead_ahead's p99 fell to 7.8 ms, but under full physics
    # that run gave up 0.97 m short (tests/test_multibody_scenarios.py).
    real_time_accept_soft: bool = False
    # Real-time mode: the iterate right after a soft step (as for real_time_accept_soft,
    # which this implies) is judged with the lifted rows past the first stage held within
    # this instead of real_time_lifted_tolerance; the first stage's rows, the obstacle
    # rows among them, stay within real_time_tolerance. None: no such iterate is judged
    # unless real_time_accept_soft. After a soft step only the lifted rows' linearization
    # error past the first stage refuses it (0.13-0.20 on point-mass obstacle_dead_ahead,
    # benchmarks/mpc_soft_iterates.py). Off: at 0.25 that run's p99 fell from 10.9-12.0
    # to 7.6-8.6 ms, but under full physics obstacle_target fell (main reaches) [-].
    real_time_soft_lifted_tolerance: typing.Optional[float] = None  # noqa: UP045
    # Real-time mode: an iterate right after the second of two elastic steps in a row
    # may be accepted by the real-time test. Off: with real_time_lifted_tolerance 0.3 it
    # halved push_recovery_3x's point-mass p99 (2 elastic QPs per period after a push
    # instead of 6), but under full physics push_recovery_2x gave up and 3x fell.
    real_time_accept_repeated_elastic: bool = False
    # Real-time mode: an iterate right after an elastic step that lowered the largest
    # row violation by less than a tenth (the linearized rows stay infeasible: more
    # elastic steps move the iterate along the least-violation points without making
    # the rows hold) may be accepted by the real-time test.
    real_time_accept_stalled_elastic: bool = False
    # Real-time mode: a proximal weight ρ [-] on the elastic QP (slacks on every
    # inequality row; not the soft QP): ½ ρ ||z + d - z₀||² added to its cost, z₀ the
    # solve's warm start (the MPC: its previous solution shifted by a period), which
    # makes the flat ℓ1 valley of an infeasible period strictly convex; the iterate
    # right after such a step may then be accepted by the real-time test. 0 (the
    # default): off.
    real_time_elastic_proximal: float = 0.0
    # Real-time mode: an elastic step whose QP relaxed the previous elastic step's rows,
    # each by its slack there within this fraction, settled the infeasibility: its
    # iterate is judged by the real-time test (and a vanished elastic step's, instead of
    # a failure). 0: off. 0.1 cut point-mass push_recovery_3x's p99 40 -> 32 ms, but
    # multibody push_recovery_2x fell and the push phases reached 4 of 10 (main 6) [-].
    real_time_elastic_settled: float = 0.0
    # `SqpSolver.prepare` (the MPC's prebuild) also sets up the elastic QP's solver
    # (slacks on every inequality row: its symbolic factorization, about 3 ms per
    # structure at load 10), which the first elastic QP of a structure pays otherwise.
    prebuild_elastic: bool = False
    # Real-time mode: PIQP's iteration limit on the regular QP; one stopped there is
    # near-infeasible and the QP with slacks follows. 30 with the settled stop: that p99
    # 23 ms, max 24; but push phases 3 of 10 (alone), push_recovery_2x fell [-].
    real_time_hard_qp_iterations: int = 200
    # Real-time mode: after this many elastic steps of one solve (k >= 1), an iterate
    # whose first stage's rows hold within real_time_tolerance is applied, the rows
    # past the first stage not judged (real-time iteration in elastic mode: the next
    # period's warm start continues from it, shifted by a period, its QPs starting at
    # the elastic QP with `elastic_start`); one whose first stage does not hold goes on
    # as without it. 0: off [-].
    real_time_elastic_carry: int = 0
    # The MPC with real_time_elastic_carry: false, the solve right after a failed MPC
    # period runs without the carry, the proximal term, the exit step and the predicted
    # start (its elastic steps go on to the real-time test, as on main): under full
    # physics the 3x push phase -0.100 s fell with them (that solve, proximal to the
    # failed period's iterate, applied its free-fall c̈ again). True (the default): that
    # solve runs as any other.
    real_time_elastic_carry_after_failure: bool = True
    # Real-time mode with elastic_start: a QP started at its slacks (the elastic QP,
    # after a period whose elastic QP relaxed rows) whose slacks relaxed nothing solved
    # the regular QP (an exact penalty, the multipliers below the price): its step is
    # taken as the regular SQP step and its iterate judged at once, instead of solving
    # the regular QP again for the step. Its step differs from the regular QP's by the
    # QP tolerance (and with real_time_elastic_proximal by the proximal term). Off: a
    # round-15 run of this kind flipped a push run (2e-4 in the step).
    real_time_elastic_exit_step: bool = False
    # Real-time mode with elastic_start: a fraction f of elastic_weight; a QP that
    # relaxed no row but whose largest inequality multiplier reached f · elastic_weight
    # makes the next QP (in this solve or, through qp_mode, the next period's) start at
    # the first QP with slacks, as after an elastic QP that relaxed rows, instead of
    # proving the regular QP infeasible first (at PIQP's iteration cap). 0: off [-].
    real_time_elastic_predict: float = 0.0
    # PIQP factors the KKT system with the inequality rows condensed (sparse_ldlt_cond)
    # in the hard and soft QPs of every program (the elastic QP keeps the plain LDLᵀ, 7 %
    # faster there); the MPC's programs with obstacle rows use it regardless. Off: on
    # the walking programs' QPs it is 18 % faster, but multibody push_recovery_3x then
    # reached at 2 of 5 push phases (falling at 3) against 3 of 5 (benchmarks/
    # push_shift_bench.py).
    condensed_kkt: bool = False
    # The elastic QP solved first with slacks on the rows the structure's last elastic
    # QP relaxed, kept when no other row's multiplier reaches elastic_weight (then it
    # is the elastic QP's solution; `planning/elastic_known_rows.py`), else the elastic
    # QP with slacks on every row. Point-mass push_recovery_3x: 5.0 -> 3.4 ms per such
    # QP, p99 41 -> 37 ms; multibody push_recovery at 2x and 3x over 9 push phases
    # (benchmarks/push_shift_bench.py) reached at 8 of 18 against 6 without it. Off:
    # with it the multibody obstacle_target fell and obstacle_dead_ahead halted and gave
    # up (both reach without it, benchmarks/multibody_scenarios.py, round 9).
    elastic_known_rows: bool = False
    # The regular QP first solved with the soft rows (the MPC's obstacle and torso rows)
    # whose linearized slack exceeds this screened out, kept where its step meets those
    # rows (then it is the regular QP's solution), else the regular QP in full
    # (`planning/far_rows.py`); 0: off [the rows' units, m² for the obstacle rows].
    # The MPC's default is 0.1 (`scenario/tree.py`; round 15: PIQP iterations 15 -> 11
    # on online_duck_torso, every row of the AVX2 multibody table as before, the 12
    # without soft rows to the bit); programs without soft rows never screen.
    far_row_margin: float = 0.0
    # The regular (hard) QP handed to PIQP in scaled units: the variables by the
    # Hessian's diagonal, each row to a largest entry of one, the cost by 10
    # (`planning/qp_scaling.py`). PIQP iterations per point-mass run: jump_slope 2184
    # -> 1338, online_duck_torso 1986 -> 1449. Off: the steps are the QP's optimum to
    # PIQP's tolerance in the scaled units, not the unscaled run's to the bit, and on
    # the AVX2 multibody table jump_slope and push_recovery_2x fell with it (both reach
    # without it; push_recovery_3x reached, duck_under fell where it gives up; round 13).
    qp_scaling: bool = False
    # Print one line per iteration.
    verbose: bool = False


@dataclass
class Solver:
    """The nonlinear programming solver; the solver is data."""

    # sqp (this package's SQP, exact curvature), snopt or ipopt (Drake's).
    name: str = "sqp"
    # The sqp solver's options (used when name is sqp).
    sqp: SqpOptions = field(default_factory=SqpOptions)
    # Options handed to snopt or ipopt as Drake SolverOptions, over the defaults in
    # planning/solve.py (used when name is snopt or ipopt).
    options: typing.Dict[str, typing.Union[bool, int, float, str]] = field(default_factory=dict)
