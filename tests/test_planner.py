"""The long-term planner of the paper's Sec. 3: solves with every solver, the physics of
the solved plan (Eq. 1), `check` catching every constraint family, the costs of
Eq. (4-6) by hand, hand-written derivatives against finite differences, the program's
size, a 30-step plan and the plan file."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import WALK_FLAT, WALK_LONG, copy_plan

from drake_locomotion.planning.check import (
    TOLERANCE,
    check_plan,
    is_feasible,
    smallest_obstacle_clearance,
)
from drake_locomotion.planning.constraints import supporting_feet
from drake_locomotion.planning.formulation import build_program, solution_vector_to_plan
from drake_locomotion.planning.long_term import plan_long_term, plan_remaining, plan_summary
from drake_locomotion.planning.plan import load_plan, plans_equal, save_plan
from drake_locomotion.planning.problem import long_term_spec, remaining_gait
from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.scenario import Obstacle, load_scenario

G = -GRAVITY[2]  # [m/s²]
SOLVERS = ["sqp", "snopt", "ipopt"]


def _walk_scenario(steps: int, meters_per_step: float = 0.25):
    """walk_flat's gait with `steps` steps and the target `meters_per_step` per step."""
    text = (
        f"{{gait: {{segments: [{{kind: walking_trot, steps: {steps}, stance_duration: 0.5}}]}},"
        f" task: {{target: [{meters_per_step * steps}, 0.0]}}}}"
    )
    return load_scenario(WALK_FLAT, scenario_text=text)


# -- walk_flat with every solver -------------------------------------------------------


@pytest.mark.parametrize("solver", SOLVERS)
def test_walk_flat_solves_within_the_papers_band(walk_flat_solves, solver):
    res = walk_flat_solves(solver)
    assert res.result.success, res.result.status
    assert res.success
    bad = {f: v for f, v in res.violations.items() if v > TOLERANCE}
    assert not bad, f"{solver}: families violated beyond {TOLERANCE}: {bad}"
    summary = plan_summary(res)
    # Fig. 7: the CoM height stays within 0.520-0.564 m, the sway under 2.8 cm.
    assert 0.520 <= summary["com_height_min"] <= summary["com_height_max"] <= 0.564, summary
    c = res.plan.com_position
    assert 0.520 <= c[:, 2].min() and c[:, 2].max() <= 0.564  # flat ground at z = 0
    assert summary["lateral_sway_max"] < 0.028
    np.testing.assert_array_less(np.abs(c[:, 1]), 0.028)
    target = np.array([2.0, 0.0])
    assert summary["final_position_error"] < 0.01
    np.testing.assert_allclose(c[-1, :2], target, atol=0.01)
    np.testing.assert_allclose(summary["final_position_error"], np.linalg.norm(c[-1, :2] - target))
    assert summary["solver"] == solver


def test_solvers_agree_on_the_cost(walk_flat_solves):
    costs = {s: walk_flat_solves(s).result.cost for s in SOLVERS}
    for s in ("snopt", "ipopt"):
        np.testing.assert_allclose(costs[s], costs["sqp"], rtol=1e-4, err_msg=str(costs))


def test_reported_cost_is_the_programs_cost(walk_flat_solves):
    """The solvers' reported optimum equals Σ of the program's cost bindings at z."""
    for s in SOLVERS:
        res = walk_flat_solves(s)
        prog, z = res.form.prog, res.result.z
        total = sum(
            float(b.evaluator().Eval(z[prog.FindDecisionVariableIndices(b.variables())])[0])
            for b in prog.GetAllCosts()
        )
        np.testing.assert_allclose(res.result.cost, total, rtol=1e-9, err_msg=s)


# -- the physics of the solved plan -----------------------------------------------------


def test_grf_is_eq1_and_cop_is_on_the_force_line(walk_flat_sqp):
    plan = walk_flat_sqp.plan
    a = plan.com_acceleration
    f = plan.grf()
    # Eq. (1): f = m (c̈ - g), g = (0, 0, -9.81).
    np.testing.assert_allclose(f, plan.mass * (a - np.array([0.0, 0.0, -9.81])), rtol=1e-12)
    np.testing.assert_allclose(plan.mass, 40.0)
    # Walking has no aerial interval; every stance force pushes up.
    assert plan.stance.all()
    assert np.all(f[:, 2] > 0), f[:, 2].min()
    cop = plan.cop()
    foothold = plan.foothold_of_sample()
    com = plan.com_position[:-1]
    # The CoP is on the support plane and on the line through the CoM along f.
    np.testing.assert_allclose(cop[:, 2], foothold[:, 2], atol=1e-12)
    np.testing.assert_allclose(np.cross(cop - com, f) / plan.mass, 0.0, atol=1e-10)
    # ... and inside the CoP box of Eq. (12) around the foothold (heading 0: x, y).
    r = walk_flat_sqp.spec.robot
    d = (cop - foothold)[:, :2]
    assert np.all(d[:, 0] >= r.cop_forward_min - 1e-7) and np.all(
        d[:, 0] <= r.cop_forward_max + 1e-7
    )
    assert np.all(d[:, 1] >= r.cop_lateral_min - 1e-7) and np.all(
        d[:, 1] <= r.cop_lateral_max + 1e-7
    )


def test_flying_trot_has_no_force_in_flight(flying_trot_sqp):
    res = flying_trot_sqp
    assert res.success, (res.result.status, res.violations)
    plan = res.plan
    aerial = ~plan.stance
    assert aerial.sum() == 3 * 6  # three flights of 0.3 s (none after the last step)
    f = plan.grf()
    np.testing.assert_allclose(f[aerial], 0.0, atol=1e-8)
    np.testing.assert_allclose(
        plan.com_acceleration[aerial], np.tile(GRAVITY, (aerial.sum(), 1)), atol=1e-10
    )
    assert np.all(f[plan.stance, 2] > 0)
    assert np.all(np.isnan(plan.cop()[aerial]))
    assert np.all(np.isnan(plan.foothold_of_sample()[aerial]))
    cop = plan.cop()[plan.stance]
    np.testing.assert_allclose(cop[:, 2], plan.foothold_of_sample()[plan.stance, 2], atol=1e-12)


# -- check catches each family --------------------------------------------------------

# Which plan arrays each family of check.py reads.
READS = {
    "dynamics": {"c", "v", "a"},
    "initial_state": {"c", "v"},
    "acceleration_eq8": {"a"},
    "unilateral_contact": {"a"},
    "friction": {"a", "p"},  # the terrain normal under the feet
    "com_bounds_eq8": {"c", "v", "p"},
    "leg_length_eq9": {"c", "p"},
    "step_length_eq10": {"p"},
    "cop_box_eq12": {"c", "v", "p", "a"},  # at both ends of each sample
    "support_line_eq13": {"c", "v", "p", "a"},
    "terrain_eq15": {"p"},
    "obstacles_eq16_17": {"c", "p"},
    "final_boxes_eq18_19": {"c", "v"},
}


def _mid_stance(spec, j):
    step = spec.schedule.steps[j]
    return (step.stance_begin + step.stance_end) // 2


def _sample_ends(plan, k):
    """The CoM at the start and at the end of sample k, integrated with its c̈_k."""
    T = plan.dt
    c, v, a = plan.com_position[k], plan.com_velocity[k], plan.com_acceleration[k]
    return c, c + T * v + 0.5 * T * T * a


def _perturb(name, plan, spec):
    """Perturbs `plan` (a copy) in place to break one family.

    Returns (family, expected violation or None, arrays touched, families that read a
    touched array but must stay feasible)."""
    c, v, a, p = plan.com_position, plan.com_velocity, plan.com_acceleration, plan.footholds
    r = spec.robot
    N = plan.num_samples
    j = 3
    k = _mid_stance(spec, j)
    if name == "dynamics":
        c[N // 2, 0] += 0.01
        return "dynamics", 0.01, {"c"}, ["acceleration_eq8", "friction"]
    if name == "initial_state":
        v[0, 0] += 0.02
        return "initial_state", 0.02, {"v"}, []
    if name == "acceleration_eq8":
        a[k, 2] = r.com_acceleration_max + 1.0  # pushing up harder than allowed
        return "acceleration_eq8", 1.0, {"a"}, ["unilateral_contact", "friction"]
    if name == "unilateral_contact":
        a[k, 2] = -G - 0.5  # the ground would pull
        return "unilateral_contact", 0.5, {"a"}, ["acceleration_eq8"]
    if name == "friction":
        a[k, 0] = r.friction_coefficient * (a[k, 2] + G) + 0.3
        return "friction", 0.3, {"a"}, ["acceleration_eq8", "unilateral_contact"]
    if name == "com_speed":
        v[k, 0] = r.com_speed_max + 0.2
        return "com_bounds_eq8", 0.2, {"v"}, []
    if name == "com_height":
        c[k, 2] = p[j, 2] + r.com_height_min - 0.03
        return "com_bounds_eq8", 0.03, {"c"}, []
    if name == "leg_length_eq9":
        p[j, 0] += 0.5
        step = spec.schedule.steps[j]
        knots = np.arange(step.stance_begin, step.stance_end + 1)
        expected = np.linalg.norm(c[knots] - p[j], axis=1).max() - r.leg_length_max
        return "leg_length_eq9", expected, {"p"}, ["terrain_eq15"]
    if name == "step_length_eq10":
        dy = np.diff(p[:, 1])  # lateral steps (heading 0)
        shift = 0.15
        expected = max(dy[j - 1] + shift - r.step_lateral_max, r.step_lateral_min - (dy[j] - shift))
        p[j, 1] += shift
        return "step_length_eq10", expected, {"p"}, ["terrain_eq15"]
    if name == "cop_box_eq12":
        a[k, 1] += 2.0  # a lateral push moves the CoP to the side
        s = a[k] - GRAVITY
        excess = -np.inf
        for c_at in _sample_ends(plan, k):  # the sample's start and end knots
            leg = c_at - p[j]
            offset_y = leg[1] - leg[2] * s[1] / s[2]  # p^p_y - p^f_y
            excess = max(excess, r.cop_lateral_min - offset_y, offset_y - r.cop_lateral_max)
        assert excess > 0.05
        return (
            "cop_box_eq12",
            excess * s[2] / G,
            {"a"},
            ["acceleration_eq8", "friction", "unilateral_contact"],
        )
    if name == "support_line_eq13":
        a[k, 1] += 0.1
        s = a[k] - GRAVITY
        line = plan.support_lines[j]  # horizontal on flat ground
        w = spec.support_line_half_width
        expected = max(
            abs(np.cross(c_at - p[j], s) @ line) / np.linalg.norm(line) - w * s[2]
            for c_at in _sample_ends(plan, k)
        )
        return (
            "support_line_eq13",
            expected,
            {"a"},
            ["cop_box_eq12", "acceleration_eq8", "friction"],
        )
    if name == "terrain_eq15":
        p[j, 2] += 0.02
        return "terrain_eq15", 0.02, {"p"}, ["step_length_eq10"]
    if name == "final_position":
        c[-1, 0] += 0.02
        expected = abs(c[-1, 0] - spec.final_position[0]) - spec.final_position_tolerance
        return "final_boxes_eq18_19", expected, {"c"}, []
    if name == "final_velocity":
        v[-1, 0] = 0.1
        return "final_boxes_eq18_19", 0.1 - spec.final_velocity_tolerance, {"v"}, []
    raise ValueError(name)


PERTURBATIONS = [
    "dynamics",
    "initial_state",
    "acceleration_eq8",
    "unilateral_contact",
    "friction",
    "com_speed",
    "com_height",
    "leg_length_eq9",
    "step_length_eq10",
    "cop_box_eq12",
    "support_line_eq13",
    "terrain_eq15",
    "final_position",
    "final_velocity",
]


@pytest.mark.parametrize("name", PERTURBATIONS)
def test_check_catches_a_violated_family(walk_flat_sqp, name):
    base = walk_flat_sqp.violations
    spec = walk_flat_sqp.spec
    plan = copy_plan(walk_flat_sqp.plan)
    family, expected, touched, still_feasible = _perturb(name, plan, spec)
    # The fixture's plan is untouched.
    assert check_plan(walk_flat_sqp.plan, spec) == base
    violations = check_plan(plan, spec)
    assert violations[family] > TOLERANCE, violations
    if expected is not None:
        np.testing.assert_allclose(violations[family], expected, rtol=1e-6, atol=1e-9)
    for other, reads in READS.items():
        if other == family:
            continue
        if not reads & touched:
            # Reads none of the perturbed arrays: bit-for-bit the same.
            assert violations[other] == base[other], (other, violations[other], base[other])
    for other in still_feasible:
        assert violations[other] <= TOLERANCE, (other, violations[other])


@pytest.mark.parametrize(
    "obstacle",
    [
        Obstacle(kind="vertical", center=[1.0, 0.0], radius=0.1, security_radius=0.05),
        Obstacle(kind="horizontal", center=[1.0, 0.54], radius=0.1, security_radius=0.05),
    ],
    ids=["vertical", "horizontal"],
)
def test_check_catches_an_obstacle_on_the_path(walk_flat_sqp, obstacle):
    plan = walk_flat_sqp.plan
    spec = dataclasses.replace(walk_flat_sqp.spec, obstacles=[obstacle])
    violations = check_plan(plan, spec)
    P = np.array(obstacle.center)
    R = obstacle.radius + obstacle.security_radius
    if obstacle.kind == "vertical":
        # Eq. (16) row 1 on the CoM knots 1..N, Eq. (17) on the footholds, in x-y.
        d = min(
            np.hypot(*(plan.com_position[1:, :2] - P).T).min(),
            np.hypot(*(plan.footholds[:, :2] - P).T).min(),
        )
    else:
        # Eq. (16) row 2 on the CoM knots, in x-z.
        d = np.hypot(*(plan.com_position[1:][:, [0, 2]] - P).T).min()
    np.testing.assert_allclose(violations["obstacles_eq16_17"], R - d, rtol=1e-9)
    assert violations["obstacles_eq16_17"] > 0.1
    for other, value in walk_flat_sqp.violations.items():
        if other != "obstacles_eq16_17":
            assert violations[other] == value, other


# -- costs of Eq. (4-6) by hand --------------------------------------------------------

TINY = (
    "{gait: {segments: [{kind: walking_trot, steps: 2, stance_duration: 0.5}]},"
    " planner: {sample_interval: 0.05},"
    " task: {start: [0.1, -0.2], target: [0.5, 0.1], desired_speed: 0.3},"
    " costs: {forward_velocity: 1.0, lateral_velocity: 3.0, vertical_velocity: 2.0,"
    " acceleration: 0.05, cop: 0.7, com_height: 50.0}}"
)


@pytest.fixture(scope="module")
def tiny_form():
    spec = long_term_spec(load_scenario(scenario_text=TINY))
    return build_program(spec)


def _eval(prog, binding, z) -> float:
    return float(
        binding.evaluator().Eval(z[prog.FindDecisionVariableIndices(binding.variables())])[0]
    )


def _arrays(form, z):
    """c, ċ, c̈, p^f and μ read from z through the program's own variable indices."""
    prog, x = form.prog, form.x

    def get(var):
        return z[prog.FindDecisionVariableIndices(var.ravel())].reshape(var.shape)

    return get(x.c), get(x.v), get(x.a), get(x.p), get(x.mu)


@pytest.mark.parametrize("point", ["initial_guess", "random"])
def test_costs_eq4_to_6_by_hand(tiny_form, point):
    form = tiny_form
    prog, spec = form.prog, form.spec
    z = prog.GetInitialGuess(prog.decision_variables())
    if point == "random":
        z = z + np.random.default_rng(5).normal(scale=0.1, size=z.shape)
    c, v, a, p, mu = _arrays(form, z)
    T = 0.05
    N = 20  # 2 steps of 0.5 s
    assert spec.schedule.num_samples == N
    w = dict(forward=1.0, lateral=3.0, vertical=2.0, acceleration=0.05, cop=0.7, height=50.0)
    step_of = np.repeat([0, 1], 10)  # sample k is on step k // 10

    # Eq. (4), velocity: T Σ_k w_f (e_f·(ċ_k - ṽ))² + w_l (e_l·(ċ_k - ṽ))² + w_z ċ_z²,
    # heading ψ from start to target, ṽ = 0.3 m/s along it.
    psi = np.arctan2(0.3, 0.4)
    e_f = np.array([np.cos(psi), np.sin(psi), 0.0])
    e_l = np.array([-np.sin(psi), np.cos(psi), 0.0])
    ref = 0.3 * e_f
    bindings = form.bindings["velocity_eq4"]
    assert len(bindings) == N
    for k in range(1, N + 1):
        res = v[k] - ref
        by_hand = T * (
            w["forward"] * (res @ e_f) ** 2
            + w["lateral"] * (res @ e_l) ** 2
            + w["vertical"] * res[2] ** 2
        )
        np.testing.assert_allclose(
            _eval(prog, bindings[k - 1], z), by_hand, rtol=1e-10, atol=1e-14, err_msg=f"knot {k}"
        )

    # Eq. (4), acceleration: ω_a T Σ_k ||c̈_k||² (all intervals in stance).
    by_hand = w["acceleration"] * T * np.sum(a**2)
    got = sum(_eval(prog, b, z) for b in form.bindings["acceleration_eq4"])
    np.testing.assert_allclose(got, by_hand, rtol=1e-10)

    # Eq. (5): ω_p T Σ_k ||r_k × f_k / m||² on the lifted μ_k ...
    got = sum(_eval(prog, b, z) for b in form.bindings["cop_eq5"])
    np.testing.assert_allclose(got, w["cop"] * T * np.sum(mu**2), rtol=1e-10)
    if point == "initial_guess":
        # ... which at the (consistent) guess is r × (c̈ - g) from c, p^f and c̈.
        r = c[:-1] - p[step_of]
        by_hand = w["cop"] * T * np.sum(np.cross(r, a - GRAVITY) ** 2)
        np.testing.assert_allclose(got, by_hand, rtol=1e-10)

    # Eq. (6): ω_z T Σ_{k=1..N} (c_k,z - p^f_z - 0.54)², the support of interval k-1.
    h = spec.robot.nominal_com_height
    np.testing.assert_allclose(h, 0.54)
    height = c[1:, 2] - p[step_of, 2]
    by_hand = w["height"] * T * np.sum((height - h) ** 2)
    got = sum(_eval(prog, b, z) for b in form.bindings["com_height_eq6"])
    np.testing.assert_allclose(got, by_hand, rtol=1e-10, atol=1e-14)


def test_program_cost_is_the_sum_of_the_families(tiny_form):
    prog = tiny_form.prog
    z = np.random.default_rng(6).normal(size=prog.num_vars())
    families = sum(
        _eval(prog, b, z)
        for name in ("velocity_eq4", "acceleration_eq4", "cop_eq5", "com_height_eq6")
        for b in tiny_form.bindings[name]
    )
    total = sum(_eval(prog, b, z) for b in prog.GetAllCosts())
    np.testing.assert_allclose(total, families, rtol=1e-12)


# -- derivatives against finite differences --------------------------------------------


@pytest.fixture(scope="module", params=["walk_flat", "walk_flat_with_obstacles"])
def walk_flat_form(request):
    spec = long_term_spec(load_scenario(WALK_FLAT))
    if request.param == "walk_flat_with_obstacles":
        spec = dataclasses.replace(
            spec,
            obstacles=[
                Obstacle(kind="vertical", center=[1.0, 0.4], radius=0.1),
                Obstacle(kind="horizontal", center=[1.5, 0.9], radius=0.1),
            ],
        )
    return build_program(spec)


def test_moment_rows_are_mu_minus_r_cross_specific_force(walk_flat_form):
    """μ_i at the start knot and μ⁺_i at the end knot of each stance sample, both with
    the sample's acceleration."""
    form = walk_flat_form
    prog, x = form.prog, form.x
    bindings = form.bindings["moment_definition"]
    assert len(bindings) == 6 * len(x.moment_intervals)
    rng = np.random.default_rng(9)
    for _ in range(3):
        z = rng.normal(size=prog.num_vars())
        c, _, a, p, mu = _arrays(form, z)
        mu_end = z[prog.FindDecisionVariableIndices(x.mu_end.ravel())].reshape(x.mu_end.shape)
        for i, (k, j) in enumerate(x.moment_intervals):
            s = a[k] - np.array([0.0, 0.0, -9.81])
            for n, (m, knot) in enumerate(((mu[i], k), (mu_end[i], k + 1))):
                expected = m - np.cross(c[knot] - p[j], s)
                got = [_eval(prog, bindings[6 * i + 3 * n + comp], z) for comp in range(3)]
                np.testing.assert_allclose(
                    got, expected, rtol=1e-10, atol=1e-12, err_msg=f"row {i}"
                )
    for b in bindings:
        np.testing.assert_allclose(
            [b.evaluator().lower_bound()[0], b.evaluator().upper_bound()[0]], 0.0
        )


# -- size, long plans, files -----------------------------------------------------------


def test_program_grows_linearly_with_steps():
    sizes = {}
    for steps in (8, 16):
        form = build_program(long_term_spec(_walk_scenario(steps)))
        sizes[steps] = (form.prog.num_vars(), form.num_constraint_rows)
    for what, i in (("num_vars", 0), ("constraint rows", 1)):
        ratio = sizes[16][i] / sizes[8][i]
        np.testing.assert_allclose(ratio, 2.0, rtol=0.10, err_msg=f"{what}: {sizes}")


def test_walk_long_30_steps_with_sqp():
    res = plan_long_term(load_scenario(WALK_LONG), name="walk_long")
    assert len(res.plan.footholds) == 30
    assert res.result.success, res.result.status
    bad = {f: v for f, v in res.violations.items() if v > TOLERANCE}
    assert not bad, bad
    assert res.success
    np.testing.assert_allclose(res.plan.com_position[-1, :2], [6.0, 0.0], atol=0.01)


def test_save_and_load_plan_round_trip(walk_flat_sqp, tmp_path):
    plan = walk_flat_sqp.plan
    path = tmp_path / "plan.npz"
    assert save_plan(plan, path) == path
    assert sorted(f.name for f in tmp_path.iterdir()) == ["plan.npz"]  # no .tmp left
    loaded = load_plan(path)
    assert plans_equal(plan, loaded)
    np.testing.assert_array_equal(loaded.com_position, plan.com_position)
    assert loaded.metadata == plan.metadata
    # Overwriting an existing file is atomic too.
    save_plan(plan, path)
    assert sorted(f.name for f in tmp_path.iterdir()) == ["plan.npz"]
    # plans_equal sees a one-ulp change.
    changed = copy_plan(plan)
    changed.com_position[5, 0] = np.nextafter(changed.com_position[5, 0], np.inf)
    assert not plans_equal(plan, changed)
    changed = copy_plan(plan)
    changed.metadata["solver"] = "other"
    assert not plans_equal(plan, changed)


# -- Eq. (12-13) at both ends of every sample, on the feet's 3-D line --------------------

SCENARIO_DIR = WALK_FLAT.parent


@pytest.fixture(scope="module")
def jump_slope_sqp():
    """The flying trot on a 5° slope: the support line rises with the terrain."""
    return plan_long_term(load_scenario(SCENARIO_DIR / "jump_slope.yaml"), name="jump_slope")


def _feet_line(plan, terrain, j):
    """foot₊ - foot₋ of step j with the feet on the terrain, by hand [m]."""
    half = 0.5 * plan.support_lines[j, :2]
    ends = [plan.footholds[j, :2] + half, plan.footholds[j, :2] - half]
    z = [float(terrain.height(*e)) for e in ends]
    return np.array([2 * half[0], 2 * half[1], z[0] - z[1]])


@pytest.mark.parametrize("which", ["walk_flat", "jump_slope"])
def test_cop_box_and_support_line_hold_at_both_ends_of_every_sample(
    walk_flat_sqp, jump_slope_sqp, which
):
    """At the start and the end of every stance sample (c(τ) integrated with the
    sample's constant c̈), the CoP is inside the box of Eq. (12) and within w of the
    3-D line between the two supporting feet (Eq. 13); at the midpoint it may leave the
    line by at most |(c̈ × g) · r̂| T² / (8 (c̈_z + g)) more (μ(τ) is quadratic in τ)."""
    res = walk_flat_sqp if which == "walk_flat" else jump_slope_sqp
    assert res.success, (res.result.status, res.violations)
    plan, spec = res.plan, res.spec
    r = spec.robot
    w = spec.support_line_half_width
    T = plan.dt
    line_zs = []
    for k in np.flatnonzero(plan.stance):
        j = plan.step_of_sample[k]
        a = plan.com_acceleration[k]
        s = a - GRAVITY
        line = _feet_line(plan, spec.terrain, j)
        line_zs.append(line[2])
        r_hat = line / np.linalg.norm(line[:2])
        e_f = np.array([np.cos(plan.headings[j]), np.sin(plan.headings[j])])
        e_l = np.array([-e_f[1], e_f[0]])
        for tau in (0.0, T, 0.5 * T):
            c = plan.com_position[k] + plan.com_velocity[k] * tau + 0.5 * a * tau**2
            leg = c - plan.footholds[j]
            # The CoP where the force line through c meets the foothold's plane.
            cop = leg[:2] - leg[2] * s[:2] / s[2]
            off_line = abs(np.cross(leg, s) @ r_hat) / s[2]
            if tau == 0.5 * T:
                bound = w + abs(np.cross(a, GRAVITY) @ r_hat) * T**2 / (8 * s[2])
                assert off_line <= bound + 1e-7, (k, off_line, bound)
                continue
            assert off_line <= w + 1e-7, (k, tau, off_line)
            assert r.cop_forward_min - 1e-7 <= cop @ e_f <= r.cop_forward_max + 1e-7, (k, tau)
            assert r.cop_lateral_min - 1e-7 <= cop @ e_l <= r.cop_lateral_max + 1e-7, (k, tau)
    if which == "jump_slope":
        # On the 5° slope the diagonal pair's front foot stands tan(5°) · 0.6 m higher.
        np.testing.assert_allclose(np.abs(line_zs), np.tan(np.radians(5.0)) * 0.6, rtol=1e-9)
    else:
        np.testing.assert_allclose(line_zs, 0.0, atol=1e-15)


def test_check_sees_the_end_of_a_sample(walk_flat_sqp):
    """A velocity change that moves only the end of sample k off the line is caught by
    the support-line family (the start knot is untouched), with the figure by hand."""
    spec = walk_flat_sqp.spec
    plan = copy_plan(walk_flat_sqp.plan)
    k = _mid_stance(spec, 3)
    j = plan.step_of_sample[k]
    line = plan.support_lines[j]
    n = np.array([-line[1], line[0], 0.0]) / np.linalg.norm(line)
    plan.com_velocity[k] += 0.6 * n  # across the line: the CoM moves off it within the sample
    violations = check_plan(plan, spec)
    s = plan.com_acceleration[k] - GRAVITY
    _, end = _sample_ends(plan, k)
    expected = abs(np.cross(end - plan.footholds[j], s) @ line) / np.linalg.norm(line)
    expected -= spec.support_line_half_width * s[2]
    assert expected > 1e-3
    np.testing.assert_allclose(violations["support_line_eq13"], expected, rtol=1e-6)


def test_check_treats_nan_as_a_violation(walk_flat_sqp):
    spec = walk_flat_sqp.spec
    plan = copy_plan(walk_flat_sqp.plan)
    plan.footholds[2, 0] = np.nan
    violations = check_plan(plan, spec)
    for family in (
        "leg_length_eq9",
        "step_length_eq10",
        "cop_box_eq12",
        "support_line_eq13",
        "terrain_eq15",
    ):
        assert violations[family] == np.inf, (family, violations[family])
    assert not is_feasible(violations)
    plan = copy_plan(walk_flat_sqp.plan)
    plan.com_acceleration[5, 1] = np.nan
    assert check_plan(plan, spec)["friction"] == np.inf


def test_friction_pyramid_is_about_the_terrain_normal(jump_slope_sqp):
    """On the 5° slope the pyramid leans with the ground: a force leaning downhill at the
    edge of the pyramid about the normal is feasible (about the vertical it would not
    be), 10 % beyond it is not, by the figure by hand; the program's rows agree."""
    res = jump_slope_sqp
    spec, form = res.spec, res.form
    plan = copy_plan(res.plan)
    mu = spec.robot.friction_coefficient
    k = _mid_stance(spec, 2)
    theta = np.radians(5.0)
    n = np.array([-np.sin(theta), 0.0, np.cos(theta)])  # the slope rises along +x
    t1 = np.array([np.cos(theta), 0.0, np.sin(theta)])  # forward, along the ground
    binding = form.bindings["friction"][0]
    A = binding.evaluator().GetDenseA()
    ub = binding.evaluator().upper_bound()
    idx = form.prog.FindDecisionVariableIndices(form.x.a[k])
    for factor, feasible in ((0.999, True), (1.1, False)):
        s = 9.0 * (n - factor * mu * t1)  # f / m, leaning downhill
        plan.com_acceleration[k] = s + GRAVITY
        got = check_plan(plan, spec)["friction"]
        if feasible:
            assert got == 0.0
            assert abs(s[0]) > mu * s[2]  # outside the pyramid about the vertical
        else:
            np.testing.assert_allclose(got, 9.0 * (factor - 1.0) * mu, rtol=1e-9)
        z = res.result.z.copy()
        z[idx] = plan.com_acceleration[k]
        rows = A @ z - ub
        np.testing.assert_allclose(max(rows.max(), 0.0), got, atol=1e-9)


# -- obstacles in the path -------------------------------------------------------------


def test_detour_guess_goes_round_a_cylinder_on_the_line():
    """The guess for a cylinder dead ahead passes it on the chosen side, clear of its
    clearance radius, and the other side's guess is its mirror image."""
    scenario = load_scenario(SCENARIO_DIR / "obstacle_dead_ahead.yaml")
    ob = scenario.obstacles[0]
    R = ob.radius + ob.security_radius
    guesses = {}
    for side in (1, -1):
        spec = long_term_spec(scenario, sides=[side])
        g = spec.guess_positions
        guesses[side] = g
        d = np.hypot(g[:, 0] - ob.center[0], g[:, 1] - ob.center[1])
        assert d.min() >= R, d.min()
        k = np.argmin(np.abs(g[:, 0] - ob.center[0]))
        assert side * g[k, 1] >= R
        np.testing.assert_allclose(g[[0, -1], :2], [[0.0, 0.0], [2.5, 0.0]], atol=1e-12)
    np.testing.assert_allclose(guesses[1][:, 1], -guesses[-1][:, 1], atol=1e-12)
    np.testing.assert_allclose(guesses[1][:, [0, 2]], guesses[-1][:, [0, 2]], atol=1e-12)


def test_obstacle_dead_ahead_plans_round_it():
    scenario = load_scenario(SCENARIO_DIR / "obstacle_dead_ahead.yaml")
    res = plan_long_term(scenario, name="obstacle_dead_ahead")
    assert res.result.success, res.result.status
    bad = {f: v for f, v in res.violations.items() if v > TOLERANCE}
    assert not bad, bad
    plan = res.plan
    ob = scenario.obstacles[0]
    R = ob.radius + ob.security_radius
    feet = supporting_feet(plan.footholds, plan.support_lines).reshape(-1, 3)
    for points in (plan.com_position, plan.footholds, feet):
        d = np.hypot(points[:, 0] - ob.center[0], points[:, 1] - ob.center[1])
        assert d.min() >= R - 1e-6, d.min()
    # It went round, on the side it reports: the CoM passes x = 1.25 (between two knots)
    # nearly R to that side.
    c = plan.com_position
    side = plan.metadata["detour_sides"][0]
    near = np.abs(c[:, 0] - ob.center[0]) < 0.05
    assert near.any()
    assert np.all(side * c[near, 1] >= 0.9 * R), c[near]
    np.testing.assert_allclose(
        c[-1, :2], [2.5, 0.0], atol=scenario.task.final_position_tolerance + 1e-6
    )
    assert plan.metadata["detour_attempts"] == 2
    # The kept side is the cheaper: its cost is at most the other's (each from its guess).
    other_sides = [-s for s in plan.metadata["detour_sides"]]
    other = _solve_other_side(scenario, other_sides)
    if other.success:
        assert res.result.cost <= other.result.cost + 1e-6, (res.result.cost, other.result.cost)


def _solve_other_side(scenario, sides):
    from drake_locomotion.planning.long_term import _solve_spec

    return _solve_spec(long_term_spec(scenario, sides=sides), scenario.solver, "other side")


# -- re-plans of the remaining task ----------------------------------------------------


@pytest.fixture(scope="module")
def step_transition_sqp():
    scenario = load_scenario(SCENARIO_DIR / "step_transition.yaml")
    return scenario, plan_long_term(scenario, name="step_transition")


def test_plan_remaining_keeps_the_jump_where_it_belongs(step_transition_sqp):
    """walk (4) -> jump (3) -> walk (4), re-planned after step 2 from a measured CoM state
    (the plan's, pushed sideways): 2 walking steps, the 3 jumps with their flights, 4
    walking steps; the same support pairs as the whole plan's steps 2..10; the measured
    position and velocity at t_0; clear of an obstacle only the MPC had seen."""
    scenario, whole = step_transition_sqp
    assert whole.success
    k = 2
    start = int(np.flatnonzero(whole.plan.step_of_sample == k)[0])
    c0 = whole.plan.com_position[start].copy()
    v0 = whole.plan.com_velocity[start] + np.array([0.0, 0.1, 0.0])
    seen = Obstacle(
        kind="horizontal",
        center=[1.7, 0.78],
        radius=0.05,
        security_radius=0.02,
        known_to_planner=False,
    )
    res = plan_remaining(
        scenario, k, c0, v0, extra_obstacles=[seen], previous_foothold=whole.plan.footholds[k - 1]
    )
    assert res.result.success, res.result.status
    bad = {f: v for f, v in res.violations.items() if v > TOLERANCE}
    assert not bad, bad
    plan = res.plan
    assert plan.gait_kinds == whole.plan.gait_kinds[k:]
    assert plan.gait_kinds == ["walking_trot"] * 2 + ["flying_trot"] * 3 + ["walking_trot"] * 4
    # The same pairs as the whole plan's steps k.. (the heading now points from the
    # measured CoM to the target, so the lines turn with it).
    np.testing.assert_array_equal(
        np.sign(plan.support_lines[:, 1]), np.sign(whole.plan.support_lines[k:, 1])
    )
    np.testing.assert_allclose(
        np.linalg.norm(plan.support_lines, axis=1),
        np.linalg.norm(whole.plan.support_lines[k:], axis=1),
    )
    # Flights after the remaining jumps (steps 2, 3, 4 of the new plan), 0.3 s each.
    for j in range(len(plan.footholds)):
        idx = np.flatnonzero(plan.step_of_sample == j)
        after = (
            plan.step_of_sample[idx[-1] + 1 : idx[-1] + 7] if idx[-1] + 1 < plan.num_samples else []
        )
        flies = len(after) > 0 and np.all(np.asarray(after) == -1)
        assert flies == (j in (2, 3, 4)), j
    np.testing.assert_allclose(plan.com_position[0], c0, atol=1e-9)
    np.testing.assert_allclose(plan.com_velocity[0], v0, atol=1e-9)
    assert any(ob is seen for ob in res.spec.obstacles)
    assert smallest_obstacle_clearance(plan.com_position[1:], plan.footholds, [seen]) >= -1e-6
    np.testing.assert_allclose(plan.com_position[-1, :2], scenario.task.target, atol=0.006)


def test_remaining_gait_cuts_the_segment_in_progress():
    scenario = load_scenario(SCENARIO_DIR / "step_transition.yaml")
    for k, expected in ((0, [4, 3, 4]), (3, [1, 3, 4]), (4, [3, 4]), (6, [1, 4]), (10, [1])):
        gait = remaining_gait(scenario.gait, k)
        assert [s.steps for s in gait.segments] == expected, k
    with pytest.raises(ValueError):
        remaining_gait(scenario.gait, 11)


def _distance_off_the_line(plan, k: int) -> float:
    """Signed distance of sample k's CoP at its start knot from its support line [m]:
    μ · r̂ / (c̈_z + g) with μ = (c_k - p^f_j) × (c̈_k - g) (flat ground)."""
    j = plan.step_of_sample[k]
    line = plan.support_lines[j]
    s = plan.com_acceleration[k] - GRAVITY
    moment = np.cross(plan.com_position[k] - plan.footholds[j], s)
    return float(moment @ line / np.linalg.norm(line[:2]) / s[2])


def _off_the_line(plan, k: int, distance: float) -> None:
    """Tilts sample k's force across its support line (a horizontal change of c̈_k,
    normal to the line) so that the CoP at the sample's start knot sits `distance` [m]
    off the line (in place). The distance is affine in the change."""
    j = plan.step_of_sample[k]
    line = plan.support_lines[j]
    n = np.array([-line[1], line[0], 0.0]) / np.linalg.norm(line[:2])
    d0 = _distance_off_the_line(plan, k)
    plan.com_acceleration[k] += n
    d1 = _distance_off_the_line(plan, k)
    plan.com_acceleration[k] += ((distance - d0) / (d1 - d0) - 1.0) * n


def test_the_first_sample_has_its_own_strip_in_the_check_and_the_rows(walk_flat_sqp):
    """`first_sample_half_width` (the MPC's current sample) widens the support-line strip
    on sample 0 alone: a CoP 2 cm off the line there violates the 12.5 mm strip and holds
    in a 3 cm one, in `check_plan` and in the program's own rows; on sample 1 the narrow
    strip still applies."""
    spec = walk_flat_sqp.spec
    assert spec.first_sample_half_width is None
    wide = dataclasses.replace(spec, first_sample_half_width=0.03)
    np.testing.assert_allclose(wide.strip_half_widths([0, 1, 5]), [0.03, 0.0125, 0.0125])
    for k, held_when_wide in ((0, True), (1, False)):
        plan = copy_plan(walk_flat_sqp.plan)
        _off_the_line(plan, k, 0.02)
        np.testing.assert_allclose(_distance_off_the_line(plan, k), 0.02, rtol=1e-9)
        assert check_plan(plan, spec)["support_line_eq13"] > 1e-3
        violated = check_plan(plan, wide)["support_line_eq13"]
        assert (violated <= TOLERANCE) == held_when_wide, (k, violated)
    # The rows of sample 0 (the first four of the linear binding: ± at its start and its
    # end knot), at the lifted point of a plan whose sample 0 is 2 cm off the line.
    plan = copy_plan(walk_flat_sqp.plan)
    _off_the_line(plan, 0, 0.02)
    for s, holds in ((spec, False), (wide, True)):
        s = dataclasses.replace(
            s, guess_accelerations=plan.com_acceleration, guess_footholds=plan.footholds
        )
        form = build_program(s)
        z = form.prog.GetInitialGuess(form.decision_variables)
        binding = form.bindings["support_line_eq13"][0]
        e = binding.evaluator()
        value = e.Eval(z[form.prog.FindDecisionVariableIndices(binding.variables())])[:4]
        ok = np.all(value <= e.upper_bound()[:4] + 1e-9) and np.all(value >= e.lower_bound()[:4])
        assert ok == holds, (value, e.upper_bound()[:4])


def test_a_known_extra_acceleration_enters_the_dynamics_rows_alone(walk_flat_sqp):
    """`external_acceleration` e (the MPC's push estimate) moves the CoM beside c̈:
    ċ_{k+1} = ċ_k + T (c̈_k + e). The lifted guess integrates it, the program's dynamics
    rows hold there, and the check against the spec without e sees T |e|∞ exactly."""
    spec = walk_flat_sqp.spec
    e = np.array([0.3, -0.2, 0.1])
    pushed = dataclasses.replace(
        spec,
        external_acceleration=e,
        guess_accelerations=walk_flat_sqp.plan.com_acceleration,
        guess_footholds=walk_flat_sqp.plan.footholds,
    )
    form = build_program(pushed)
    z = form.prog.GetInitialGuess(form.decision_variables)
    binding = form.bindings["dynamics"][0]
    rows = binding.evaluator()
    value = rows.Eval(z[form.prog.FindDecisionVariableIndices(binding.variables())])
    np.testing.assert_allclose(value, rows.lower_bound(), atol=1e-12)
    plan = solution_vector_to_plan(form, z)
    assert check_plan(plan, pushed)["dynamics"] < 1e-12
    T = spec.schedule.dt
    np.testing.assert_allclose(check_plan(plan, spec)["dynamics"], T * 0.3, rtol=1e-9)
    # The contact rows see c̈ alone: the accelerations are the guess's, untouched.
    np.testing.assert_allclose(plan.com_acceleration, walk_flat_sqp.plan.com_acceleration)
