"""The parts of the closed loop that do not depend on the plant (paper Sec. 4, Fig. 1):

    com_state --> VectorFieldSystem --guidance--> MpcSystem --mpc_solution--> (plant side)
    com_state --> MpcSystem;  MpcSystem --mpc_solution--> VectorFieldSystem (failures)
    PerturbationSource --disturbance_acceleration--> (plant side)

and the VectorLogSinks of a run. A plant side has a `com_state` (6) output [m, m/s] and
takes the MPC's `force` (3) [N] or `mpc_solution`, and the push acceleration (3) [m/s²].
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from pydrake.geometry import MeshcatVisualizer
from pydrake.systems.framework import Diagram, DiagramBuilder, OutputPort
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.plan import Plan
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import Gait, Scenario
from drake_locomotion.systems.mpc_system import MpcSystem
from drake_locomotion.systems.perturbation import PerturbationSource
from drake_locomotion.systems.vector_field_system import VectorFieldSystem


def nominal_step_duration(gait: Gait) -> float:
    """Stance plus aerial duration of the gait's last segment [s]: the nominal step
    beyond the plan."""
    last = gait.segments[-1]
    return last.stance_duration + last.aerial_duration


@dataclass
class ReactivePlanner:
    """The systems `add_reactive_planner` added."""

    vector_field: VectorFieldSystem
    mpc: MpcSystem
    # The scenario's pushes as an acceleration over time.
    pushes: PerturbationSource
    # Control period T [s].
    dt: float


def add_reactive_planner(
    builder: DiagramBuilder,
    scenario: Scenario,
    plan: Plan,
    *,
    mpc: Mpc | None = None,
    planner: Callable = plan_long_term,
) -> ReactivePlanner:
    """Adds the VectorFieldSystem ("vector_field"), the MpcSystem ("mpc") and the
    PerturbationSource ("perturbation") to `builder`, with guidance and the MPC's
    failures connected; the caller connects both `com_state` inputs, uses `force` (or
    `mpc_solution`) and `disturbance_acceleration` for its plant. `mpc` defaults to
    `Mpc(scenario, plan)`; `planner` is the vector field's long-term re-planner."""
    mpc = mpc or Mpc(scenario, plan)
    vector_field = builder.AddNamedSystem(
        "vector_field",
        VectorFieldSystem(scenario, plan, mpc.horizon_samples, mpc.dt, planner=planner),
    )
    mpc_system = builder.AddNamedSystem("mpc", MpcSystem(mpc, scenario.robot.mass))
    builder.Connect(vector_field.GetOutputPort("guidance"), mpc_system.GetInputPort("guidance"))
    # Repeated MPC failures halt the robot and re-plan, like leaving the convergence space.
    builder.Connect(
        mpc_system.GetOutputPort("mpc_solution"), vector_field.GetInputPort("mpc_solution")
    )
    pushes = builder.AddNamedSystem(
        "perturbation",
        PerturbationSource(
            scenario.simulation.pushes,
            plan.step_start_times(),
            nominal_step_duration(scenario.gait),
        ),
    )
    return ReactivePlanner(vector_field, mpc_system, pushes, float(mpc.dt))


def connect_com_state(builder: DiagramBuilder, com_state: OutputPort, planner: ReactivePlanner):
    """Feeds the plant side's `com_state` to the vector field and the MPC, and exports
    it and the MPC's solution as the Diagram's `com_state` and `mpc_solution`."""
    builder.Connect(com_state, planner.vector_field.GetInputPort("com_state"))
    builder.Connect(com_state, planner.mpc.GetInputPort("com_state"))
    builder.ExportOutput(com_state, "com_state")
    builder.ExportOutput(planner.mpc.GetOutputPort("mpc_solution"), "mpc_solution")


@dataclass
class RunLoggers:
    """VectorLogSinks of a run, at the control period: the CoM state (6) [m, m/s], the
    push acceleration (3) [m/s²] and the vector field's deviation ε (1) [m]."""

    com: VectorLogSink
    disturbance: VectorLogSink
    deviation: VectorLogSink


def add_run_loggers(
    builder: DiagramBuilder, com_state: OutputPort, planner: ReactivePlanner
) -> RunLoggers:
    """Logs `com_state`, the pushes and ε every `planner.dt` ("com_log",
    "disturbance_log", "deviation_log")."""
    loggers = []
    for port, name in (
        (com_state, "com_log"),
        (planner.pushes.GetOutputPort("disturbance_acceleration"), "disturbance_log"),
        (planner.vector_field.GetOutputPort("deviation"), "deviation_log"),
    ):
        logger = LogVectorOutput(port, builder, publish_period=planner.dt)
        logger.set_name(name)
        loggers.append(logger)
    return RunLoggers(*loggers)


@dataclass
class ClosedLoop:
    """What `simulation.run` reads of a built closed loop, whatever the plant."""

    diagram: Diagram
    planner: ReactivePlanner
    loggers: RunLoggers
    # With a meshcat: the visualizer whose recording becomes the replay (the quadruped
    # posed from the plan, or the multibody robot), else None.
    recorder: MeshcatVisualizer | None
