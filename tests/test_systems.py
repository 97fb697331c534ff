"""The reactive loop's LeafSystems and Diagram (drake_locomotion.systems,
diagrams.point_mass) and its run (simulation.run on the point mass).

Unit tests on hand-made inputs (Eq. 1 plus a push, push windows, the vector field's
guidance and its halt / re-plan logic on a synthetic straight plan), the Diagram's
wiring, and short closed loops on walk_flat with the real MPC: tracking without pushes,
recovery from a push, and an injected MPC failure.
"""

from __future__ import annotations

import dataclasses
import gc
import weakref
from types import SimpleNamespace

import numpy as np
import pytest
from helpers import WALK_FLAT, copy_plan
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, InputPortIndex, LeafSystem

from drake_locomotion.diagrams.point_mass import build_point_mass_diagram
from drake_locomotion.planning.plan import Plan
from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.run_result import SUMMARY_KEYS
from drake_locomotion.scenario import Push, load_scenario
from drake_locomotion.simulation import run as simulate
from drake_locomotion.systems.perturbation import PerturbationSource, PushSteps
from drake_locomotion.systems.point_mass_plant import PointMassPlant
from drake_locomotion.systems.vector_field_system import (
    HALT,
    TRACK,
    VectorFieldSystem,
    remaining_from_step,
)
from drake_locomotion.terrain import TerrainModel

# Control period and horizon of the synthetic vector field tests [s], [-].
DT = 0.05
HORIZON = 6
# Speed of the synthetic straight plan along x [m/s].
SPEED = 0.4


def straight_plan(start=(0.0, 0.0), duration: float = 2.0) -> Plan:
    """A hand-made plan: the CoM at 0.54 m moving along +x at SPEED from `start`."""
    n = int(round(duration / DT))
    times = np.arange(n + 1) * DT
    position = np.zeros((n + 1, 3))
    position[:, 0] = start[0] + SPEED * times
    position[:, 1] = start[1]
    position[:, 2] = 0.54
    velocity = np.tile([SPEED, 0.0, 0.0], (n + 1, 1))
    steps = n // 10
    footholds = np.stack(
        [position[::10][:steps, 0], position[::10][:steps, 1], np.zeros(steps)], axis=1
    )
    return Plan(
        dt=DT,
        mass=40.0,
        times=times,
        com_position=position,
        com_velocity=velocity,
        com_acceleration=np.zeros((n, 3)),
        footholds=footholds,
        step_of_sample=np.repeat(np.arange(steps), 10)[:n],
        headings=np.zeros(steps),
        support_lines=np.zeros((steps, 3)),
        supports=["diagonal"] * steps,
        gait_kinds=["walking_trot"] * steps,
        initial_foothold=np.array([start[0], start[1], 0.0]),
    )


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(WALK_FLAT)


def _vector_field(scenario, planner=None):
    plan = straight_plan()
    kwargs = {} if planner is None else {"planner": planner}
    system = VectorFieldSystem(scenario, plan, HORIZON, DT, **kwargs)
    context = system.CreateDefaultContext()
    return system, context


def _fix_com(system, context, position, velocity=(0.0, 0.0, 0.0)):
    system.GetInputPort("com_state").FixValue(context, np.concatenate([position, velocity]))


# ----------------------------------------------------------------------------------
# PointMassPlant, PerturbationSource.


def test_point_mass_plant_derivative_is_eq1_plus_push():
    mass = 40.0
    plant = PointMassPlant(
        mass, initial_position=[0.1, 0.2, 0.54], initial_velocity=[0.3, -0.1, 0.05]
    )
    context = plant.CreateDefaultContext()
    f = np.array([12.0, -4.0, 410.0])
    a_push = np.array([0.3, 0.1, -0.2])
    plant.GetInputPort("force").FixValue(context, f)
    plant.GetInputPort("disturbance_acceleration").FixValue(context, a_push)
    derivatives = plant.AllocateTimeDerivatives()
    plant.CalcTimeDerivatives(context, derivatives)
    xdot = derivatives.CopyToVector()
    np.testing.assert_allclose(xdot[:3], [0.3, -0.1, 0.05])
    np.testing.assert_allclose(xdot[3:], f / mass + GRAVITY + a_push)
    np.testing.assert_allclose(
        plant.GetOutputPort("com_state").Eval(context), [0.1, 0.2, 0.54, 0.3, -0.1, 0.05]
    )


def test_perturbation_source_windows():
    pushes = [
        Push(time_window=[0.2, 0.4], acceleration=[1.0, 0.0, 0.0]),
        Push(steps=[1, 2], acceleration=[0.0, 0.3, 0.0]),
        # Beyond the 4 planned steps: step 5 is [2.5, 3.0) on the nominal clock.
        Push(steps=[5], acceleration=[0.0, 0.0, -0.5]),
    ]
    source = PerturbationSource(pushes, np.array([0.0, 0.5, 1.0, 1.5]), 0.5)
    windows = source.push_windows()
    np.testing.assert_allclose(
        [(t0, t1) for t0, t1, _ in windows], [(0.2, 0.4), (0.5, 1.5), (2.5, 3.0)]
    )
    context = source.CreateDefaultContext()
    port = source.GetOutputPort("disturbance_acceleration")
    expected = {
        0.1: [0, 0, 0],
        0.3: [1, 0, 0],
        0.45: [0, 0, 0],
        0.5: [0, 0.3, 0],
        1.49: [0, 0.3, 0],
        1.5: [0, 0, 0],
        2.6: [0, 0, -0.5],
        3.0: [0, 0, 0],
    }
    for t, a in expected.items():
        context.SetTime(t)
        np.testing.assert_allclose(port.Eval(context), a, err_msg=f"t = {t}")


class _StepSampler(LeafSystem):
    """Reads its input at every step of period h, as a discrete plant does."""

    def __init__(self, h: float):
        super().__init__()
        self.input = self.DeclareVectorInputPort("a", 3)
        self.samples: list[tuple[float, np.ndarray]] = []
        self.DeclarePeriodicDiscreteUpdateEvent(h, 0.0, self._sample)

    def _sample(self, context, state):
        self.samples.append((context.get_time(), self.input.Eval(context).copy()))


def test_push_steps_hold_the_source_value_at_every_plant_step():
    """PushSteps: at each step time k h a plant reads a_push(k h) of the
    PerturbationSource, edges on the step grid and off it (0.2005, 0.3333) alike."""
    h = 0.001
    pushes = [
        Push(time_window=[0.0, 0.1], acceleration=[1.0, 0.0, 0.0]),
        Push(time_window=[0.2005, 0.3333], acceleration=[0.0, 2.0, 0.0]),
        Push(time_window=[0.3, 0.3], acceleration=[0.0, 0.0, 5.0]),  # empty
    ]
    source = PerturbationSource(pushes, np.array([0.0, 0.5]), 0.5)
    builder = DiagramBuilder()
    builder.AddSystem(source)
    steps = builder.AddSystem(PushSteps(source, h))
    sampler = builder.AddSystem(_StepSampler(h))
    builder.Connect(steps.disturbance_output, sampler.input)
    Simulator(builder.Build()).AdvanceTo(0.4)
    assert len(sampler.samples) == 400  # t = 0, h, ..., 0.399
    for t, a in sampler.samples:
        np.testing.assert_array_equal(a, source.acceleration_at(t), err_msg=f"t = {t}")
    on = [t for t, a in sampler.samples if a[1] > 0.0]
    assert on[0] == pytest.approx(0.201) and on[-1] == pytest.approx(0.333)


# ----------------------------------------------------------------------------------
# VectorFieldSystem.


def test_guidance_on_the_path(scenario):
    system, context = _vector_field(scenario)
    _fix_com(system, context, [0.4, 0.0, 0.54], [SPEED, 0.0, 0.0])
    g = system.GetOutputPort("guidance").Eval(context)
    assert g.mode == TRACK and g.plan_version == 0
    assert g.desired_velocity.shape == (HORIZON, 3)
    np.testing.assert_allclose(
        g.desired_velocity, np.tile([SPEED, 0.0, 0.0], (HORIZON, 1)), atol=1e-9
    )
    np.testing.assert_allclose([g.eps, g.reference_time], [0.0, 1.0], atol=1e-9)
    np.testing.assert_allclose(system.GetOutputPort("deviation").Eval(context), [0.0], atol=1e-12)


def test_guidance_beside_the_path_pulls_back(scenario):
    system, context = _vector_field(scenario)
    _fix_com(system, context, [0.4, 0.1, 0.54])
    g = system.GetOutputPort("guidance").Eval(context)
    params = scenario.vector_field
    assert g.mode == TRACK
    np.testing.assert_allclose(g.eps, 0.1)
    np.testing.assert_allclose(system.GetOutputPort("deviation").Eval(context), [0.1])
    v = g.desired_velocity
    np.testing.assert_allclose(v[:, 0], SPEED, atol=1e-9)
    np.testing.assert_allclose(v[:, 2], 0.0)
    # Toward the path (ε > 0 on the left: v_y < 0), slower as ε shrinks (Eq. 23-24).
    assert np.all(v[:, 1] < 0.0) and np.all(np.diff(v[:, 1]) > 0.0)
    assert (
        -v[0, 1]
        <= params.convergence_speed
        * (0.1 / params.convergence_distance) ** params.convergence_ratio
    )


def test_guidance_outside_the_convergence_space_halts(scenario):
    system, context = _vector_field(scenario)
    _fix_com(system, context, [0.4, -0.5, 0.54], [SPEED, 0.0, 0.0])
    g = system.GetOutputPort("guidance").Eval(context)
    np.testing.assert_allclose(g.eps, -0.5)
    assert g.mode == HALT
    np.testing.assert_array_equal(g.desired_velocity, np.zeros((HORIZON, 3)))


def test_halt_then_replan_from_the_current_position(scenario):
    calls = []

    def planner(scenario_, *, start, start_velocity, from_step, extra_obstacles, start_heading):
        calls.append(
            dict(
                start=np.array(start),
                velocity=np.array(start_velocity),
                from_step=from_step,
                heading=start_heading,
            )
        )
        return SimpleNamespace(plan=straight_plan(start=tuple(start[:2])), success=True)

    system, context = _vector_field(scenario, planner)
    simulator = Simulator(system, context)
    _fix_com(system, simulator.get_mutable_context(), [0.4, 0.5, 0.54], [0.2, 0.0, 0.0])
    simulator.AdvanceTo(0.01)  # the update at t = 0: still moving, halted, no re-plan
    state = system.get_state(simulator.get_context())
    assert state.mode == HALT and state.halt_times == (0.0,) and not calls
    np.testing.assert_allclose(state.max_abs_eps, 0.5)

    _fix_com(system, simulator.get_mutable_context(), [0.4, 0.5, 0.54], [0.01, 0.0, 0.0])
    simulator.AdvanceTo(0.06)  # the update at t = 0.05: stopped, re-plans
    state = system.get_state(simulator.get_context())
    assert len(calls) == 1
    # The remaining task from the measured CoM state, not from rest at the nominal height.
    np.testing.assert_allclose(calls[0]["start"], [0.4, 0.5, 0.54])
    np.testing.assert_allclose(calls[0]["velocity"], [0.01, 0.0, 0.0])
    assert calls[0]["from_step"] >= 0
    # The robot's yaw: the heading of the old plan's step (straight_plan's, along x).
    assert calls[0]["heading"] == 0.0
    assert state.mode == TRACK and state.plan_version == 1 and state.replans == 1
    np.testing.assert_allclose(state.replan_times, [0.05])
    g = system.GetOutputPort("guidance").Eval(simulator.get_context())
    assert g.mode == TRACK and g.plan_version == 1
    np.testing.assert_allclose(g.eps, 0.0, atol=1e-9)


def test_failed_replan_stays_halted_and_counts(scenario):
    def planner(scenario_, **kwargs):
        return SimpleNamespace(plan=None, success=False)

    system, context = _vector_field(scenario, planner)
    simulator = Simulator(system, context)
    _fix_com(system, simulator.get_mutable_context(), [0.4, 0.5, 0.54])
    simulator.AdvanceTo(0.3)
    state = system.get_state(simulator.get_context())
    # One attempt at t = 0, the next waits REPLAN_RETRY_INTERVAL (1 s).
    assert state.mode == HALT and state.replan_failures == 1 and state.plan_version == 0


# ----------------------------------------------------------------------------------
# The Diagram.


def test_diagram_ports_are_connected_as_documented(scenario, walk_flat_sqp):
    built = build_point_mass_diagram(scenario, walk_flat_sqp.plan, TerrainModel(scenario.terrain))
    diagram = built.diagram
    names = {s.get_name() for s in diagram.GetSystems()}
    assert {"plant", "perturbation", "vector_field", "mpc"} <= names
    connections = {
        (dst.get_name(), dst.get_input_port(int(i)).get_name()): (
            src.get_name(),
            src.get_output_port(int(o)).get_name(),
        )
        for (dst, i), (src, o) in diagram.connection_map().items()
    }
    expected = {
        ("plant", "force"): ("mpc", "force"),
        ("plant", "disturbance_acceleration"): ("perturbation", "disturbance_acceleration"),
        ("vector_field", "com_state"): ("plant", "com_state"),
        ("mpc", "com_state"): ("plant", "com_state"),
        ("mpc", "guidance"): ("vector_field", "guidance"),
        ("com_log", "data"): ("plant", "com_state"),
        ("disturbance_log", "data"): ("perturbation", "disturbance_acceleration"),
        ("deviation_log", "data"): ("vector_field", "deviation"),
    }
    for key, value in expected.items():
        assert connections.get(key) == value, key
    assert diagram.num_input_ports() == 0
    # Optional inputs, documented as such: the MPC's measured foothold comes from the
    # multibody robot's controller only.
    optional = {("mpc", "measured_foothold")}
    for system in diagram.GetSystems():
        for i in range(system.num_input_ports()):
            if (system.get_name(), system.get_input_port(i).get_name()) in optional:
                continue
            assert (system, InputPortIndex(i)) in diagram.connection_map(), (
                system.get_name(),
                system.get_input_port(i).get_name(),
            )
    assert {diagram.get_output_port(i).get_name() for i in range(diagram.num_output_ports())} == {
        "com_state",
        "mpc_solution",
    }
    # Before the first solve the force holds the plant up: f = -m g.
    context = diagram.CreateDefaultContext()
    mpc = built.planner.mpc
    force = mpc.GetOutputPort("force").Eval(mpc.GetMyContextFromRoot(context))
    np.testing.assert_allclose(force, -scenario.robot.mass * GRAVITY)


# ----------------------------------------------------------------------------------
# Closed loops with the real MPC (a few seconds each).


def _with_time_limit(scenario, time_limit, **simulation):
    return dataclasses.replace(
        scenario,
        simulation=dataclasses.replace(scenario.simulation, time_limit=time_limit, **simulation),
    )


@pytest.mark.slow
def test_closed_loop_follows_the_plan_without_pushes(scenario, walk_flat_sqp):
    plan = walk_flat_sqp.plan
    run = simulate(_with_time_limit(scenario, 2.5), plan, progress=False)
    assert not run.success and run.mpc_failures == 0 and run.replans == 0
    # The point mass's summary has the point-mass keys only.
    assert run.plant == "point_mass" and list(run.summary()) == list(SUMMARY_KEYS)
    np.testing.assert_allclose(run.times[-1], 2.5)
    reference = np.array([plan.sample(t)[0] for t in run.times])
    error = run.com_position - reference
    # Spatial tracking lags a little in time along x; across and in height it is tight.
    assert np.max(np.abs(error[:, 0])) < 0.05, np.max(np.abs(error[:, 0]))
    assert np.max(np.abs(error[:, 1])) < 0.01, np.max(np.abs(error[:, 1]))
    assert np.max(np.abs(error[:, 2])) < 0.01, np.max(np.abs(error[:, 2]))
    assert run.max_deviation < 0.01
    assert run.steps_taken == 5  # steps 0-4; the solve at 2.5 s is past the end
    np.testing.assert_allclose(run.footholds[:5, :2], plan.footholds[:5, :2], atol=0.05)


def test_a_run_does_not_keep_its_mpc_alive(scenario, walk_flat_sqp):
    """pydrake keeps a Python LeafSystem alive after its Diagram is gone; `run` drops
    the MpcSystem's Mpc (and its horizon structures) so that a process running many
    simulations does not keep each one's."""
    scenario = _with_time_limit(scenario, 0.2)
    mpc = Mpc(scenario, walk_flat_sqp.plan)
    alive = weakref.ref(mpc)
    run = simulate(scenario, walk_flat_sqp.plan, progress=False, mpc=mpc)
    assert run.times[-1] > 0.1 and run.mpc_failures == 0
    del mpc
    gc.collect()
    assert alive() is None


@pytest.mark.slow
def test_closed_loop_recovers_from_a_lateral_push(scenario, walk_flat_sqp):
    push = Push(steps=[1], acceleration=[0.0, 0.3, 0.0])
    run = simulate(
        _with_time_limit(scenario, 3.0, pushes=[push]), walk_flat_sqp.plan, progress=False
    )
    assert run.mpc_failures == 0 and run.replans == 0
    t0, t1, _ = run.push_windows[0]
    np.testing.assert_allclose([t0, t1], [0.5, 1.0])
    assert np.all(run.push_active[(run.times >= 0.5) & (run.times < 1.0)])
    assert not np.any(run.push_active[run.times < 0.5])
    eps = run.deviation
    peak = int(np.argmax(np.abs(eps)))
    assert eps[peak] > 0.03, eps[peak]  # pushed to the left
    assert run.times[peak] > 1.0  # the deviation peaks after the push ends ...
    assert abs(eps[-1]) < 0.3 * eps[peak]  # ... and shrinks back toward the path
    assert np.all(np.diff(np.abs(eps[peak:])) < 1e-3)


@pytest.mark.slow
def test_injected_mpc_failures_are_survived_and_counted(scenario, walk_flat_sqp, monkeypatch):
    calls = {"n": 0}
    original = Mpc.solve

    def flaky_solve(self, state, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 5:
            raise RuntimeError("injected solver crash")
        new_state, solution = original(self, state, *args, **kwargs)
        if calls["n"] == 12:
            solution = dataclasses.replace(solution, success=False, status="injected failure")
        return new_state, solution

    monkeypatch.setattr(Mpc, "solve", flaky_solve)
    plan = walk_flat_sqp.plan
    run = simulate(_with_time_limit(scenario, 1.5), plan, progress=False)
    assert run.mpc_failures == 2
    # One solve per period, t = 0 (at initialization), 0.05, ..., 1.45 s.
    assert calls["n"] == len(run.solve_times) == 30
    np.testing.assert_allclose(run.times[-1], 1.5)
    reference = np.array([plan.sample(t)[0] for t in run.times])
    assert np.max(np.linalg.norm(run.com_position - reference, axis=1)) < 0.05


@pytest.mark.slow
def test_repeated_mpc_failures_halt_and_replan(scenario, walk_flat_sqp, monkeypatch):
    # Solves 10-12 fail in a row (max_consecutive_failures = 3): the vector field halts
    # the robot, re-plans once it has stopped, and the run still reaches the target.
    calls = {"n": 0}
    original = Mpc.solve

    def failing_solve(self, state, com_position, com_velocity, desired, tau, t=0.0, halt=False):
        calls["n"] += 1
        if 10 <= calls["n"] <= 12:
            return self.failure(state, "injected failure", 0.0, tau, t)
        return original(self, state, com_position, com_velocity, desired, tau, t=t, halt=halt)

    monkeypatch.setattr(Mpc, "solve", failing_solve)
    run = simulate(scenario, walk_flat_sqp.plan, progress=False)
    assert run.mpc_failures == 3
    assert len(run.halt_times) == 1 and run.halt_times[0] < 0.8
    assert run.replans == 1
    assert run.success, run.termination


def test_replans_start_from_the_step_in_progress(walk_flat_sqp):
    """The re-plan's first step is the gait's step in progress where the robot is on the
    plan (flight samples count for the step before), offset by where a re-planned plan
    itself started."""
    plan = copy_plan(walk_flat_sqp.plan)
    starts = plan.step_start_times()
    for j in (0, 3, len(starts) - 1):
        assert remaining_from_step(plan, starts[j] + 0.5 * plan.dt) == j
    plan.metadata["from_step"] = 5
    assert remaining_from_step(plan, starts[2] + 0.5 * plan.dt) == 7
