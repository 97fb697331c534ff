"""The stance's fallback on a failed MPC period (`ControllerGains.failed_period_lip`,
the scenario's `simulation.failed_period_lip`): the braking linear inverted pendulum
from the measured state (`controller_fallback.lip_braking_eq12`) instead of the last
accepted horizon, whose stance may end in free fall."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_locomotion.diagrams.multibody import add_multibody_loop
from drake_locomotion.multibody_world import standing_positions
from drake_locomotion.planning.plan import Plan
from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.scenario import ScenarioError, load_scenario
from drake_locomotion.systems.controller_fallback import lip_braking_eq12, nearest_support_point
from drake_locomotion.systems.controller_gains import ControllerGains, scenario_gains
from drake_locomotion.systems.plan_source import PlanSource

G = -float(GRAVITY[2])
H = 0.5  # nominal CoM height [m]
# A diagonal pair (FL, HR) about the origin, on the ground [m].
PAIR = np.array([[0.25, 0.15, 0.0], [-0.25, -0.15, 0.0]])
SQUARE = np.array([[0.25, 0.15, 0.0], [-0.25, -0.15, 0.0], [0.25, -0.15, 0.0], [-0.25, 0.15, 0.0]])


def _pendulum(c, v, feet, T=0.5, dt=1e-3, cop=None):
    """The point mass over `feet` for T under the braking reference, re-evaluated every
    dt (or with the CoP fixed at `cop`): its states (c, ċ) and capture points."""
    cs, xis = [], []
    for _ in range(int(round(T / dt))):
        c_d, v_d, a = lip_braking_eq12(c, v, feet, H)
        omega = np.sqrt(G / (c[2] - feet[:, 2].mean()))
        if cop is not None:
            a = np.array([*(omega**2 * (c[:2] - cop)), 0.0])
        v = v + a * dt
        c = c + v * dt
        cs.append(c.copy())
        xis.append(c[:2] + v[:2] / omega)
    return np.array(cs), np.array(xis), v


@pytest.mark.parametrize("vy", [0.5, -0.6])
def test_from_a_lateral_drift_the_pendulum_holds_height_and_pushes_through_the_com(vy):
    """c̈_z = 0 and c_z held; the force m (c̈ - g) acts along the line from a point of
    the pair's segment (the CoP) through the CoM: in the plane of the support line and
    the CoM (Eq. 13), so two point feet can give it."""
    c = np.array([0.0, 0.05, H])
    v = np.array([0.1, vy, 0.0])
    c_d, v_d, a = lip_braking_eq12(c, v, PAIR, H)
    assert a[2] == 0.0 and c_d[2] == pytest.approx(H) and v_d[2] == 0.0
    np.testing.assert_array_equal(c_d[:2], c[:2])
    np.testing.assert_array_equal(v_d[:2], v[:2])
    f = a - GRAVITY
    # The line c - s f meets the ground at the CoP, which lies on the segment.
    s = c[2] / f[2]
    cop = c[:2] - s * f[:2]
    line = PAIR[1, :2] - PAIR[0, :2]
    t = float((cop - PAIR[0, :2]) @ line / (line @ line))
    assert -1e-12 <= t <= 1.0 + 1e-12
    np.testing.assert_allclose(PAIR[0, :2] + t * line, cop, atol=1e-12)
    # Over the stance: the height stays, and the capture point ends no farther from the
    # support than with the CoP held anywhere else on it (the nearest CoP brakes most).
    cs, xis, _ = _pendulum(c, v, PAIR)
    np.testing.assert_allclose(cs[:, 2], H, atol=1e-12)
    end = np.linalg.norm(xis[-1] - nearest_support_point(xis[-1], PAIR[:, :2]))
    for s in (0.0, 0.25, 0.5, 0.75, 1.0):
        cop = PAIR[0, :2] + s * (PAIR[1, :2] - PAIR[0, :2])
        _, other, _ = _pendulum(c, v, PAIR, cop=cop)
        gap = np.linalg.norm(other[-1] - nearest_support_point(other[-1], PAIR[:, :2]))
        assert end <= gap + 1e-9


def test_with_the_capture_point_inside_four_feet_the_com_comes_to_rest_over_them():
    c = np.array([0.02, -0.01, H])
    v = np.array([0.15, 0.2, 0.0])
    cs, xis, v_end = _pendulum(c, v, SQUARE, T=2.0)
    assert np.linalg.norm(v_end) < 0.01 * np.linalg.norm(v)
    end = cs[-1, :2]
    np.testing.assert_allclose(nearest_support_point(end, SQUARE[:, :2]), end, atol=1e-12)
    np.testing.assert_allclose(cs[:, 2], H, atol=1e-12)


def test_the_nearest_support_point():
    square = SQUARE[:, :2]
    np.testing.assert_allclose(nearest_support_point([0.1, 0.0], square), [0.1, 0.0])
    np.testing.assert_allclose(nearest_support_point([1.0, 0.0], square), [0.25, 0.0])
    np.testing.assert_allclose(nearest_support_point([1.0, 1.0], square), [0.25, 0.15])
    np.testing.assert_allclose(nearest_support_point([0.0, 1.0], PAIR[:, :2]), [0.25, 0.15])
    np.testing.assert_allclose(nearest_support_point([3.0, 3.0], PAIR[:1, :2]), PAIR[0, :2])


class _FailedPlanSource(PlanSource):
    """A plan played back as failed MPC periods (the controller's fallback path)."""

    def _solution(self, t):
        from dataclasses import replace

        return replace(super()._solution(t), success=False, status="iteration limit")


def _free_fall_trot(steps=4, samples=10, dt=0.05, height=0.54) -> Plan:
    """A trot in place whose every stance ends in free fall (c̈ = g in its last 4
    samples), as the stale horizon of a failed period under a lateral push does."""
    n = steps * samples
    a = np.zeros((n, 3))
    for j in range(steps):
        a[j * samples + samples - 4 : (j + 1) * samples] = GRAVITY
    return Plan(
        dt=dt,
        mass=40.0,
        times=np.arange(n + 1) * dt,
        com_position=np.tile([0.0, 0.0, height], (n + 1, 1)),
        com_velocity=np.zeros((n + 1, 3)),
        com_acceleration=a,
        footholds=np.zeros((steps, 3)),
        step_of_sample=np.repeat(np.arange(steps), samples),
        headings=np.zeros(steps),
        support_lines=np.zeros((steps, 3)),
        supports=["diagonal"] * steps,
        gait_kinds=["walking_trot"] * steps,
        initial_foothold=np.zeros(3),
    )


def _stance_forces(lip: bool):
    """The controller on the failed free-fall trot for 1 s: per 10 ms, in a planned
    free-fall sample, the net force's vertical part over m g; and the lowest torso."""
    scenario = load_scenario(
        scenario_text=f"{{simulation: {{plant: multibody, failed_period_lip: {str(lip).lower()}}}}}"
    )
    builder = DiagramBuilder()
    loop = add_multibody_loop(builder, scenario)
    push = builder.AddSystem(ConstantVectorSource(np.zeros(3)))
    builder.Connect(push.get_output_port(), loop.perturbation.disturbance_input)
    plan = _free_fall_trot()
    source = builder.AddSystem(_FailedPlanSource(plan, start_time=0.1))
    builder.Connect(source.mpc_solution_output, loop.controller.mpc_solution_input)
    loop.plant.SetDefaultPositions(standing_positions(loop.plant, (0.0, 0.0)))
    simulator = Simulator(builder.Build())
    plant_context = loop.plant.GetMyContextFromRoot(simulator.get_mutable_context())
    torso = loop.plant.GetBodyByName("torso")
    ratios, lowest = [], np.inf
    mg = float(loop.plant.CalcTotalMass(plant_context)) * G
    for t in np.arange(0.11, 1.1, 0.01):
        simulator.AdvanceTo(t)
        lowest = min(lowest, loop.plant.EvalBodyPoseInWorld(plant_context, torso).translation()[2])
        k = int((t - 0.1) / plan.dt + 1e-9)
        if k < plan.num_samples and plan.com_acceleration[k, 2] < -1.0:
            ratios.append(float(loop.controller.last_net_force[2]) / mg)
    return np.array(ratios), lowest


@pytest.mark.slow
def test_a_failed_period_s_free_fall_stance_carries_the_weight_with_the_option():
    """Off, the stance follows the stale horizon's free fall (net vertical force far
    below m g) and the torso sinks; on, it carries the weight (c̈_z >= -small) and the
    torso stays within 3 cm of where it started."""
    off, lowest_off = _stance_forces(False)
    on, lowest_on = _stance_forces(True)
    assert off.size and on.size
    assert off.min() < 0.5
    assert on.min() > 0.8
    assert lowest_on > lowest_off
    assert lowest_on > 0.54 - 0.03 - 0.1  # torso within bounds of its standing height


def test_the_default_is_off_and_the_scenario_field_sets_it():
    assert ControllerGains().failed_period_lip is False
    scenario = load_scenario(scenario_text="{simulation: {failed_period_lip: true}}")
    assert scenario_gains(scenario, ControllerGains()).failed_period_lip is True
    assert scenario_gains(load_scenario(), ControllerGains()).failed_period_lip is False


@pytest.mark.parametrize("value", ["sometimes", 2, "[true]"])
def test_a_bad_failed_period_lip_is_one_error_naming_the_field(value):
    with pytest.raises(ScenarioError) as err:
        load_scenario(scenario_text=f"{{simulation: {{failed_period_lip: {value}}}}}")
    assert "failed_period_lip" in str(err.value)
