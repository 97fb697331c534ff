"""The long-term planner of the paper's Sec. 3: solves with every solver, the physics of
the solved plan (Eq. 1), `check` catching every constraint family, the costs of
Eq. (4-6) by hand, hand-written derivatives against finite differences, the program's
size, a 30-step plan and the plan file."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import WALK_FLAT, WALK_LONG, copy_plan

from drake_locomotion.planning.check import TOLERANCE, check_plan
from drake_locomotion.planning.formulation import build_program
from drake_locomotion.planning.long_term import plan_long_term, plan_summary
from drake_locomotion.planning.plan import load_plan, plans_equal, save_plan
from drake_locomotion.planning.problem import long_term_spec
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
    "friction": {"a"},
    "com_bounds_eq8": {"c", "v", "p"},
    "leg_length_eq9": {"c", "p"},
    "step_length_eq10": {"p"},
    "cop_box_eq12": {"c", "p", "a"},
    "support_line_eq13": {"c", "p", "a"},
    "terrain_eq15": {"p"},
    "obstacles_eq16_17": {"c", "p"},
    "final_boxes_eq18_19": {"c", "v"},
}


def _mid_stance(spec, j):
    step = spec.schedule.steps[j]
    return (step.stance_begin + step.stance_end) // 2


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
        leg = c[k] - p[j]
        s = a[k] - GRAVITY
        offset_y = leg[1] - leg[2] * s[1] / s[2]  # p^p_y - p^f_y
        excess = max(r.cop_lateral_min - offset_y, offset_y - r.cop_lateral_max)
        assert excess > 0.05
        return (
            "cop_box_eq12",
            excess * s[2] / G,
            {"a"},
            ["acceleration_eq8", "friction", "unilateral_contact"],
        )
    if name == "support_line_eq13":
        a[k, 1] += 0.1
        mu = np.cross(c[k] - p[j], a[k] - GRAVITY)
        line = plan.support_lines[j]
        expected = abs(mu @ line) / np.linalg.norm(line)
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
    form = walk_flat_form
    prog, x = form.prog, form.x
    bindings = form.bindings["moment_definition"]
    assert len(bindings) == 3 * len(x.moment_intervals)
    rng = np.random.default_rng(9)
    for _ in range(3):
        z = rng.normal(size=prog.num_vars())
        c, _, a, p, mu = _arrays(form, z)
        for i, (k, j) in enumerate(x.moment_intervals):
            expected = mu[i] - np.cross(c[k] - p[j], a[k] - np.array([0.0, 0.0, -9.81]))
            got = [_eval(prog, bindings[3 * i + comp], z) for comp in range(3)]
            np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-12, err_msg=f"row {i}")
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
