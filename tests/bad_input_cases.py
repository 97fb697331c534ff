"""The bad inputs `test_bad_input.py` runs through every app: each a scenario file's text
(or a directory, or bytes), extra arguments, and the words its one error line must hold
(the file and the field, and the cause)."""

from __future__ import annotations

import os
from dataclasses import dataclass, field

APPS = ("plan", "simulate")


def walk(*lines: str) -> str:
    """A one-scenario file `walk` with the given section lines (two-space indented)."""
    return "walk:\n" + "".join(f"  {line}\n" for line in lines)


IPOPT = "solver: {name: ipopt, options: %s}"
SNOPT = "solver: {name: snopt, options: %s}"
PUSH = "simulation: {time_limit: 40.0, pushes: [%s]}"
DIRECTORY = object()  # the scenario file is a directory


@dataclass
class Case:
    # The scenario file's content (str or bytes), None for walk_flat.yaml, DIRECTORY.
    text: object
    # Extra arguments; "{tmp}" is the test's temporary directory.
    args: list = field(default_factory=list)
    # Words the error line must hold: the file and the field (and the cause).
    words: list = field(default_factory=list)
    apps: tuple = APPS


CASES = {
    # The file itself.
    "binary_png": Case(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe", words=["bad.yaml", "UTF-8"]),
    "binary_random": Case(bytes(range(256)) * 4, words=["bad.yaml", "UTF-8"]),
    "latin1_comment": Case(
        b"walk:\n  robot: {mass: 40.0}  # caf\xe9\n", words=["bad.yaml", "UTF-8", "offset"]
    ),
    "nul_bytes": Case("walk:\n  robot: {mass: 40.0}\x00\x00\n", words=["bad.yaml", "YAML"]),
    "directory": Case(DIRECTORY, words=["bad.yaml", "directory"]),
    "device_as_scenario_file": Case(
        None, ["--scenario_file", os.devnull], [os.devnull, "regular file"]
    ),
    "empty_file": Case("", words=["bad.yaml", "mapping"]),
    "top_level_list": Case("- walk\n- run\n", words=["bad.yaml", "mapping"]),
    "top_level_scalar": Case("just text\n", words=["bad.yaml", "mapping"]),
    "integer_scenario_name": Case(
        "1: {robot: {mass: 40.0}}\n", words=["bad.yaml", "scenario name"]
    ),
    "duplicate_section": Case(
        walk("robot: {mass: 40.0}", "robot: {mass: 50.0}"),
        words=["bad.yaml", "line 3", "robot", "twice"],
    ),
    "duplicate_field": Case(
        walk("robot: {mass: 40.0, mass: 50.0}"), words=["bad.yaml", "mass", "twice"]
    ),
    "deep_nesting": Case(
        "walk: " + "[" * 2000 + "]" * 2000 + "\n", words=["bad.yaml", "nested too deeply"]
    ),
    "python_tag": Case(
        walk("robot: !!python/object:os.system {}"), words=["bad.yaml", "line 2", "YAML"]
    ),
    "alias_bomb": Case(
        walk(
            "terrain: {kind: height_map, map_heights: [&r ["
            + ", ".join(["0.0"] * 1000)
            + "]"
            + ", *r" * 2000
            + "]}"
        ),
        words=["bad.yaml", "terrain.map_heights", "values"],
    ),
    # A key whose value is not a mapping.
    "scenario_is_integer": Case("walk: 3\n", words=["bad.yaml", "walk", "mapping"]),
    "scenario_is_list": Case("walk: [1, 2]\n", words=["bad.yaml", "walk", "mapping"]),
    "scenario_is_false": Case("walk: false\n", words=["bad.yaml", "walk", "mapping"]),
    "scenario_is_empty_string": Case("walk: ''\n", words=["bad.yaml", "walk", "mapping"]),
    "scenario_is_null": Case("walk:\n", words=["bad.yaml", "walk", "{}"]),
    "robot_is_integer": Case(walk("robot: 3"), words=["bad.yaml", "robot", "mapping"]),
    "walk_is_list": Case(walk("gait: [1, 2]"), words=["bad.yaml", "gait", "mapping"]),
    "task_is_string": Case(walk("task: far"), words=["bad.yaml", "task", "mapping"]),
    "robot_is_null": Case(walk("robot:"), words=["bad.yaml", "robot", "{}"]),
    "segment_is_number": Case(
        walk("gait: {segments: [4]}"), words=["bad.yaml", "gait.segments[0]", "mapping"]
    ),
    "unknown_field_suggests": Case(
        walk("robot: {mas: 40.0}"), words=["bad.yaml", "robot.mas", "did you mean 'mass'"]
    ),
    "scenario_text_not_mapping": Case(
        None, ["--scenario_text", "{robot: 3}"], ["--scenario_text", "robot", "mapping"]
    ),
    # Huge, infinite and NaN numbers, anywhere numbers go.
    "mass_1e308": Case(walk("robot: {mass: 1e308}"), words=["bad.yaml", "robot.mass", "kg"]),
    "mass_inf": Case(walk("robot: {mass: .inf}"), words=["bad.yaml", "robot.mass", "finite"]),
    "mass_nan": Case(walk("robot: {mass: .nan}"), words=["bad.yaml", "robot.mass", "nan"]),
    "mass_negative": Case(walk("robot: {mass: -40.0}"), words=["bad.yaml", "robot.mass"]),
    "mass_boolean": Case(walk("robot: {mass: true}"), words=["bad.yaml", "robot.mass", "number"]),
    "mass_quoted": Case(walk("robot: {mass: '40'}"), words=["bad.yaml", "robot.mass", "number"]),
    "mass_overflowing_exponent": Case(
        walk("robot: {mass: 1e400}"), words=["bad.yaml", "robot.mass"]
    ),
    "target_1e308": Case(
        walk("task: {target: [1e308, 0.0]}"), words=["bad.yaml", "task.target[0]", "m"]
    ),
    "start_nan": Case(
        walk("task: {start: [.nan, 0.0]}"), words=["bad.yaml", "task.start[0]", "nan"]
    ),
    "stance_1e308": Case(
        walk("gait: {segments: [{kind: walking_trot, steps: 8, stance_duration: 1e308}]}"),
        words=["bad.yaml", "gait.segments[0].stance_duration", "s"],
    ),
    "steps_huge_integer": Case(
        walk("gait: {segments: [{kind: walking_trot, steps: 100000000000000000000}]}"),
        words=["bad.yaml", "gait.segments[0].steps", "digits"],
    ),
    "sample_interval_tiny": Case(
        walk("planner: {sample_interval: 1e-300}"), words=["bad.yaml", "planner.sample_interval"]
    ),
    "radius_inf": Case(
        walk("obstacles: [{kind: vertical, center: [1.0, 0.5], radius: .inf}]"),
        words=["bad.yaml", "obstacles[0].radius"],
    ),
    "map_height_nan": Case(
        walk("terrain: {kind: height_map, map_heights: [[0.0, 0.0], [0.0, .nan]]}"),
        words=["bad.yaml", "terrain.map_heights[1][1]", "nan"],
    ),
    "cost_negative": Case(walk("costs: {cop: -1.0}"), words=["bad.yaml", "costs.cop"]),
    "speed_1e308": Case(
        walk("vector_field: {convergence_speed: 1e308}"),
        words=["bad.yaml", "vector_field.convergence_speed", "m/s"],
    ),
    "horizon_huge": Case(
        walk("mpc: {horizon_steps: 1000000}"), words=["bad.yaml", "mpc.horizon_steps"]
    ),
    "takeoff_hold_zero": Case(
        walk("mpc: {takeoff_phase: {max_hold_samples: -1}}"),
        words=["bad.yaml", "mpc.takeoff_phase.max_hold_samples"],
    ),
    "takeoff_phase_unknown_field": Case(
        walk("mpc: {takeoff_phase: {hold_samples: 2}}"),
        words=["bad.yaml", "mpc.takeoff_phase.hold_samples"],
    ),
    "mpc_reseed_at_predicted_com_negative": Case(
        walk("mpc: {reseed_at_predicted_com: -0.5}"),
        words=["bad.yaml", "mpc.reseed_at_predicted_com", "m"],
    ),
    "mpc_reseed_at_predicted_com_text": Case(
        walk("mpc: {reseed_at_predicted_com: far}"),
        words=["bad.yaml", "mpc.reseed_at_predicted_com"],
    ),
    "planner_step_forward_max_above_robot": Case(
        walk("planner: {step_forward_max: 0.5}"),
        words=["bad.yaml", "planner.step_forward_max"],
    ),
    "planner_step_forward_max_text": Case(
        walk("planner: {step_forward_max: long}"),
        words=["bad.yaml", "planner.step_forward_max"],
    ),
    "takeoff_rows_reach_range": Case(
        walk("planner: {takeoff_rows: {reach: 0}}"),
        words=["bad.yaml", "planner.takeoff_rows.reach"],
    ),
    "takeoff_rows_pitch_range": Case(
        walk("planner: {takeoff_rows: {torso_pitch_deg: 60}}"),
        words=["bad.yaml", "planner.takeoff_rows.torso_pitch_deg"],
    ),
    "takeoff_rows_acceleration_text": Case(
        walk("planner: {takeoff_rows: {acceleration: strong}}"),
        words=["bad.yaml", "planner.takeoff_rows.acceleration"],
    ),
    "takeoff_rows_straddle_only_number": Case(
        walk("planner: {takeoff_rows: {straddle_only: 1}}"),
        words=["bad.yaml", "planner.takeoff_rows.straddle_only"],
    ),
    "takeoff_rows_in_mpc_text": Case(
        walk("planner: {takeoff_rows: {in_mpc: always}}"),
        words=["bad.yaml", "planner.takeoff_rows.in_mpc"],
    ),
    "flight_duration_min_above_max": Case(
        walk(
            "gait: {segments: [{kind: walking_trot, steps: 8, stance_duration: 0.5, timing:"
            " {aerial_duration: [0.0, 0.3], flight_duration_min: 0.5}}]}"
        ),
        words=["bad.yaml", "gait.segments[0].timing.flight_duration_min", "max"],
    ),
    "flight_duration_min_negative": Case(
        walk(
            "gait: {segments: [{kind: walking_trot, steps: 8, stance_duration: 0.5, timing:"
            " {aerial_duration: [0.0, 0.3], flight_duration_min: -0.1}}]}"
        ),
        words=["bad.yaml", "gait.segments[0].timing.flight_duration_min"],
    ),
    "flight_duration_min_fixed_flight": Case(
        walk(
            "gait: {segments: [{kind: walking_trot, steps: 8, stance_duration: 0.5, timing:"
            " {stance_duration: [0.3, 0.6], flight_duration_min: 0.2}}]}"
        ),
        words=["bad.yaml", "gait.segments[0].timing.flight_duration_min", "aerial_duration"],
    ),
    "takeoff_rows_acceleration_eq8_number": Case(
        walk("planner: {takeoff_rows: {acceleration_eq8: 1}}"),
        words=["bad.yaml", "planner.takeoff_rows.acceleration_eq8"],
    ),
    "takeoff_rows_acceleration_eq8_in_mpc_text": Case(
        walk("planner: {takeoff_rows: {acceleration_eq8_in_mpc: yes please}}"),
        words=["bad.yaml", "planner.takeoff_rows.acceleration_eq8_in_mpc"],
    ),
    "takeoff_rows_not_a_mapping": Case(
        walk("planner: {takeoff_rows: true}"),
        words=["bad.yaml", "planner.takeoff_rows"],
    ),
    "failed_foothold_max_shift_range": Case(
        walk("simulation: {failed_foothold_max_shift: 0.5}"),
        words=["bad.yaml", "simulation.failed_foothold_max_shift"],
    ),
    "failed_foothold_max_shift_text": Case(
        walk("simulation: {failed_foothold_max_shift: far}"),
        words=["bad.yaml", "simulation.failed_foothold_max_shift"],
    ),
    "force_every_range": Case(
        walk("simulation: {force_every: 0}"),
        words=["bad.yaml", "simulation.force_every"],
    ),
    "force_every_fraction": Case(
        walk("simulation: {force_every: 1.5}"),
        words=["bad.yaml", "simulation.force_every"],
    ),
    "force_every_adaptive_alone": Case(
        walk("simulation: {force_every: 1, force_every_adaptive: true}"),
        words=["bad.yaml", "simulation.force_every_adaptive", "force_every >= 2"],
    ),
    "force_every_adaptive_number": Case(
        walk("simulation: {force_every: 2, force_every_adaptive: 1}"),
        words=["bad.yaml", "simulation.force_every_adaptive"],
    ),
    "swing_edge_measured_number": Case(
        walk("simulation: {swing_edge_measured: 1}"),
        words=["bad.yaml", "simulation.swing_edge_measured", "bool"],
    ),
    "accept_elastic_step_length_number": Case(
        walk("mpc: {accept_elastic_step_length: 2}"),
        words=["bad.yaml", "mpc.accept_elastic_step_length"],
    ),
    "mpc_landing_height_min_text": Case(
        walk("mpc: {landing_height_min: sometimes}"),
        words=["bad.yaml", "mpc.landing_height_min"],
    ),
    "mpc_landing_height_min_number": Case(
        walk("mpc: {landing_height_min: 0.3}"),
        words=["bad.yaml", "mpc.landing_height_min"],
    ),
    "simulation_landing_gap_pair_only_text": Case(
        walk("simulation: {landing_gap_pair_only: sometimes}"),
        words=["bad.yaml", "simulation.landing_gap_pair_only"],
    ),
    "simulation_landing_gap_pair_only_number": Case(
        walk("simulation: {landing_gap_pair_only: 0.5}"),
        words=["bad.yaml", "simulation.landing_gap_pair_only"],
    ),
    "simulation_landing_gap_timed_text": Case(
        walk("simulation: {landing_gap_timed: often}"),
        words=["bad.yaml", "simulation.landing_gap_timed"],
    ),
    "mpc_predicted_landing_height_min_text": Case(
        walk("mpc: {predicted_landing_height_min: sometimes}"),
        words=["bad.yaml", "mpc.predicted_landing_height_min"],
    ),
    "mpc_landing_sqp_iterations_zero": Case(
        walk("mpc: {landing_sqp_iterations: 0}"),
        words=["bad.yaml", "mpc.landing_sqp_iterations"],
    ),
    "mpc_landing_sqp_iterations_text": Case(
        walk("mpc: {landing_sqp_iterations: many}"),
        words=["bad.yaml", "mpc.landing_sqp_iterations"],
    ),
    "mpc_guess_foothold_of_step_text": Case(
        walk("mpc: {guess_foothold_of_step: perhaps}"),
        words=["bad.yaml", "mpc.guess_foothold_of_step"],
    ),
    "mpc_guess_step_after_flight_from_plan_text": Case(
        walk("mpc: {guess_step_after_flight_from_plan: perhaps}"),
        words=["bad.yaml", "mpc.guess_step_after_flight_from_plan"],
    ),
    "mpc_flight_elastic_iterate_warm_start_text": Case(
        walk("mpc: {flight_elastic_iterate_warm_start: 2}"),
        words=["bad.yaml", "mpc.flight_elastic_iterate_warm_start"],
    ),
    "mpc_flight_elastic_carry_text": Case(
        walk("mpc: {flight_elastic_carry: carry}"),
        words=["bad.yaml", "mpc.flight_elastic_carry"],
    ),
    "mpc_step_pieces_from_plan_text": Case(
        walk("mpc: {step_pieces_from_plan: sometimes}"),
        words=["bad.yaml", "mpc.step_pieces_from_plan"],
    ),
    "mpc_flight_warm_start_text": Case(
        walk("mpc: {flight_warm_start: landing}"),
        words=["bad.yaml", "mpc.flight_warm_start"],
    ),
    "mpc_flight_warm_start_number": Case(
        walk("mpc: {flight_warm_start: 1.0}"),
        words=["bad.yaml", "mpc.flight_warm_start"],
    ),
    "mpc_flight_condensed_kkt_text": Case(
        walk("mpc: {flight_condensed_kkt: condensed}"),
        words=["bad.yaml", "mpc.flight_condensed_kkt"],
    ),
    "mpc_flight_condensed_kkt_number": Case(
        walk("mpc: {flight_condensed_kkt: 1.0}"),
        words=["bad.yaml", "mpc.flight_condensed_kkt"],
    ),
    "mpc_halt_foothold_at_com_text": Case(
        walk("mpc: {halt_foothold_at_com: always}"),
        words=["bad.yaml", "mpc.halt_foothold_at_com"],
    ),
    "mpc_halt_foothold_at_com_number": Case(
        walk("mpc: {halt_foothold_at_com: 0.3}"),
        words=["bad.yaml", "mpc.halt_foothold_at_com"],
    ),
    "mpc_halt_foothold_at_com_after_first_text": Case(
        walk("mpc: {halt_foothold_at_com_after_first: second}"),
        words=["bad.yaml", "mpc.halt_foothold_at_com_after_first"],
    ),
    "mpc_halt_foothold_at_com_after_first_number": Case(
        walk("mpc: {halt_foothold_at_com_after_first: 2}"),
        words=["bad.yaml", "mpc.halt_foothold_at_com_after_first"],
    ),
    "mpc_halt_foothold_at_com_after_applied_text": Case(
        walk("mpc: {halt_foothold_at_com_after_applied: applied}"),
        words=["bad.yaml", "mpc.halt_foothold_at_com_after_applied"],
    ),
    "mpc_halt_foothold_at_com_after_applied_number": Case(
        walk("mpc: {halt_foothold_at_com_after_applied: 1}"),
        words=["bad.yaml", "mpc.halt_foothold_at_com_after_applied"],
    ),
    "mpc_last_step_guess_full_middle_text": Case(
        walk("mpc: {last_step_guess_full_middle: whole}"),
        words=["bad.yaml", "mpc.last_step_guess_full_middle"],
    ),
    "mpc_last_step_guess_full_middle_number": Case(
        walk("mpc: {last_step_guess_full_middle: 1}"),
        words=["bad.yaml", "mpc.last_step_guess_full_middle"],
    ),
    "takeoff_lag_text": Case(
        walk("mpc: {takeoff_phase: {min_lag: soon}}"),
        words=["bad.yaml", "mpc.takeoff_phase.min_lag"],
    ),
    "simulation_time_limit_inf": Case(
        walk("simulation: {time_limit: .inf}"), words=["bad.yaml", "simulation.time_limit"]
    ),
    "time_step_zero": Case(
        walk("simulation: {multibody_time_step: 0.0}"),
        words=["bad.yaml", "simulation.multibody_time_step"],
    ),
    "slope_1e308": Case(
        walk("terrain: {kind: slope, slope_angle_deg: 1e308}"),
        words=["bad.yaml", "terrain.slope_angle_deg", "deg"],
    ),
    "sqp_tolerance_nan": Case(
        walk("solver: {name: sqp, sqp: {tolerance: .nan}}"),
        words=["bad.yaml", "solver.sqp.tolerance"],
    ),
    "mpc_sqp_iterations_huge": Case(
        walk("mpc: {solver: {name: sqp, sqp: {max_iterations: 1000000000000}}}"),
        words=["bad.yaml", "mpc.solver.sqp.max_iterations"],
    ),
    "mpc_far_row_margin_negative": Case(
        walk("mpc: {solver: {name: sqp, sqp: {far_row_margin: -0.1}}}"),
        words=["bad.yaml", "mpc.solver.sqp.far_row_margin"],
    ),
    "mpc_soft_lifted_tolerance_one": Case(
        walk("mpc: {solver: {name: sqp, sqp: {real_time_soft_lifted_tolerance: 1.0}}}"),
        words=["bad.yaml", "mpc.solver.sqp.real_time_soft_lifted_tolerance"],
    ),
    "mpc_soft_lifted_tolerance_text": Case(
        walk("mpc: {solver: {name: sqp, sqp: {real_time_soft_lifted_tolerance: wide}}}"),
        words=["bad.yaml", "mpc.solver.sqp.real_time_soft_lifted_tolerance"],
    ),
    "mpc_far_row_margin_text": Case(
        walk("mpc: {solver: {name: sqp, sqp: {far_row_margin: far}}}"),
        words=["bad.yaml", "mpc.solver.sqp.far_row_margin"],
    ),
    "mpc_qp_scaling_not_a_bool": Case(
        walk("mpc: {solver: {name: sqp, sqp: {qp_scaling: 10}}}"),
        words=["bad.yaml", "mpc.solver.sqp.qp_scaling"],
    ),
    "friction_negative": Case(
        walk("robot: {friction_coefficient: -0.5}"),
        words=["bad.yaml", "robot.friction_coefficient"],
    ),
    "too_many_samples": Case(
        walk(
            "gait: {segments: [{kind: walking_trot, steps: 1000, stance_duration: 60.0}]}",
            "task: {target: [1.0, 0.0]}",
        ),
        words=["bad.yaml", "gait.segments", "samples"],
    ),
    "scenario_text_inf": Case(
        None,
        ["--scenario_text", "{task: {target: [.inf, 0]}}"],
        ["--scenario_text", "task.target[0]"],
    ),
    # Pushes, at load time.
    "push_nan": Case(
        walk(PUSH % "{steps: [1], acceleration: [.nan, 0.0, 0.0]}"),
        words=["bad.yaml", "simulation.pushes[0].acceleration[0]", "nan"],
    ),
    "push_1e308": Case(
        walk(PUSH % "{steps: [1], acceleration: [0.0, 1e308, 0.0]}"),
        words=["bad.yaml", "simulation.pushes[0].acceleration[1]", "m/s²"],
    ),
    "push_inf": Case(
        walk(PUSH % "{steps: [1], acceleration: [0.0, 0.0, -.inf]}"),
        words=["bad.yaml", "simulation.pushes[0].acceleration[2]"],
    ),
    "push_two_components": Case(
        walk(PUSH % "{steps: [1], acceleration: [0.3, 0.0]}"),
        words=["bad.yaml", "simulation.pushes[0].acceleration", "(x, y, z)"],
    ),
    "push_step_negative": Case(
        walk(PUSH % "{steps: [-1], acceleration: [0.3, 0.0, 0.0]}"),
        words=["bad.yaml", "simulation.pushes[0].steps[0]"],
    ),
    "push_steps_reversed": Case(
        walk(PUSH % "{steps: [3, 1], acceleration: [0.3, 0.0, 0.0]}"),
        words=["bad.yaml", "simulation.pushes[0].steps", "after"],
    ),
    "push_three_steps": Case(
        walk(PUSH % "{steps: [1, 2, 3], acceleration: [0.3, 0.0, 0.0]}"),
        words=["bad.yaml", "simulation.pushes[0].steps"],
    ),
    "push_step_float": Case(
        walk(PUSH % "{steps: [1.5], acceleration: [0.3, 0.0, 0.0]}"),
        words=["bad.yaml", "simulation.pushes[0].steps[0]", "integer"],
    ),
    "push_window_reversed": Case(
        walk(PUSH % "{time_window: [2.0, 1.0], acceleration: [0.3, 0.0, 0.0]}"),
        words=["bad.yaml", "simulation.pushes[0].time_window", "before"],
    ),
    "push_window_after_time_limit": Case(
        walk(PUSH % "{time_window: [50.0, 51.0], acceleration: [0.3, 0.0, 0.0]}"),
        words=["bad.yaml", "simulation.pushes[0].time_window", "time_limit"],
    ),
    "push_window_negative": Case(
        walk(PUSH % "{time_window: [-1.0, 1.0], acceleration: [0.3, 0.0, 0.0]}"),
        words=["bad.yaml", "simulation.pushes[0].time_window[0]"],
    ),
    "push_window_nan": Case(
        walk(PUSH % "{time_window: [1.0, .nan], acceleration: [0.3, 0.0, 0.0]}"),
        words=["bad.yaml", "simulation.pushes[0].time_window[1]", "nan"],
    ),
    "push_window_one_time": Case(
        walk(PUSH % "{time_window: [1.0], acceleration: [0.3, 0.0, 0.0]}"),
        words=["bad.yaml", "simulation.pushes[0].time_window"],
    ),
    "push_without_window": Case(
        walk(PUSH % "{acceleration: [0.3, 0.0, 0.0]}"),
        words=["bad.yaml", "simulation.pushes[0]", "steps"],
    ),
    # Solver options, against what each solver accepts.
    "ipopt_unknown_option": Case(
        walk(IPOPT % "{tol_x: 1.0e-6}"),
        words=["bad.yaml", "solver.options.tol_x", "unknown IPOPT option", "'tol'"],
    ),
    "ipopt_misspelled_option": Case(
        walk(IPOPT % "{max_iters: 50}"),
        words=["bad.yaml", "solver.options.max_iters", "'max_iter'"],
    ),
    "ipopt_integer_given_real": Case(
        walk(IPOPT % "{max_iter: 10.5}"), words=["bad.yaml", "solver.options.max_iter", "integer"]
    ),
    "ipopt_bad_setting": Case(
        walk(IPOPT % "{mu_strategy: adaptve}"),
        words=["bad.yaml", "solver.options.mu_strategy", "'adaptive'"],
    ),
    "ipopt_out_of_range": Case(
        walk(IPOPT % "{tol: -1.0}"), words=["bad.yaml", "solver.options.tol", "(0, inf)"]
    ),
    "ipopt_string_for_real": Case(
        walk(IPOPT % "{tol: small}"), words=["bad.yaml", "solver.options.tol", "number"]
    ),
    "ipopt_nan": Case(walk(IPOPT % "{tol: .nan}"), words=["bad.yaml", "solver.options.tol"]),
    "ipopt_unavailable_linear_solver": Case(
        walk(IPOPT % "{linear_solver: ma27}"),
        words=["bad.yaml", "solver.options.linear_solver", "spral"],
    ),
    "ipopt_snopt_option": Case(
        walk(IPOPT % "{Major iterations limit: 10}"),
        words=["bad.yaml", "solver.options.'Major iterations limit'", "SNOPT"],
    ),
    "snopt_unknown_option": Case(
        walk(SNOPT % "{Major iteration limit: 10}"),
        words=["bad.yaml", "solver.options.'Major iteration limit'", "'Major iterations limit'"],
    ),
    "snopt_ipopt_option": Case(
        walk(SNOPT % "{tol: 1.0e-6}"), words=["bad.yaml", "solver.options.tol", "IPOPT"]
    ),
    "snopt_string_for_integer": Case(
        walk(SNOPT % "{Major iterations limit: many}"),
        words=["bad.yaml", "solver.options.'Major iterations limit'", "integer"],
    ),
    "snopt_out_of_range": Case(
        walk(SNOPT % "{Major optimality tolerance: -1.0}"),
        words=["bad.yaml", "solver.options.'Major optimality tolerance'"],
    ),
    "snopt_file_unit": Case(
        walk(SNOPT % "{Insert file: 1}"),
        words=["bad.yaml", "solver.options.'Insert file'", "Print file"],
    ),
    "snopt_bad_setting": Case(
        walk(SNOPT % "{Hessian: bogus}"),
        words=["bad.yaml", "solver.options.Hessian", "full memory"],
    ),
    "snopt_huge_integer": Case(
        walk(SNOPT % "{Iterations limit: 1e30}"),
        words=["bad.yaml", "solver.options.'Iterations limit'", "32-bit"],
    ),
    "sqp_with_drake_options": Case(
        walk("solver: {name: sqp, options: {tol: 1.0e-6}}"),
        words=["bad.yaml", "solver.options", "solver.sqp"],
    ),
    "mpc_ipopt_unknown_option": Case(
        walk("mpc: {solver: {name: ipopt, options: {bogus_option: 1}}}"),
        words=["bad.yaml", "mpc.solver.options.bogus_option"],
    ),
    "option_value_is_list": Case(
        walk(IPOPT % "{tol: [1, 2]}"), words=["bad.yaml", "solver.options.tol"]
    ),
    "solver_flag_then_bad_option": Case(
        None,
        ["--solver", "ipopt", "--scenario_text", "{solver: {options: {max_itr: 5}}}"],
        ["walk_flat.yaml", "solver.options.max_itr", "'max_iter'"],
    ),
    "solver_name_in_capitals": Case(
        walk("solver: {name: SNOPT}"), words=["bad.yaml", "solver.name", "did you mean 'snopt'"]
    ),
    "gait_kind_misspelled": Case(
        walk("gait: {segments: [{kind: walking_trott}]}"),
        words=["bad.yaml", "gait.segments[0].kind", "'walking_trot'"],
    ),
    "plant_misspelled": Case(
        walk("simulation: {plant: multi_body}"),
        words=["bad.yaml", "simulation.plant", "'multibody'"],
    ),
    "too_many_obstacles": Case(
        walk(
            "obstacles: ["
            + ", ".join(["{kind: vertical, center: [1.0, 3.0], radius: 0.1}"] * 101)
            + "]"
        ),
        words=["bad.yaml", "obstacles", "at most"],
    ),
    "unknown_solver_flag": Case(
        None, ["--solver", "knitro"], ["walk_flat.yaml", "solver.name", "knitro"]
    ),
    # The task itself is impossible.
    "start_in_horizontal_obstacle": Case(
        walk("obstacles: [{kind: horizontal, center: [0.0, 0.5], radius: 0.2}]"),
        words=["bad.yaml", "task.start", "obstacles[0]"],
    ),
    # Output paths, found before solving.
    "summary_is_directory": Case(
        None, ["--summary_json", "{tmp}"], ["--summary_json", "directory"]
    ),
    "summary_under_a_file": Case(
        None,
        ["--summary_json", "{tmp}/bad.yaml/summary.json"],
        ["--summary_json", "not a directory"],
    ),
    "summary_unwritable": Case(
        None,
        ["--summary_json", "/proc/no_such_dir/summary.json"],
        ["/proc/no_such_dir/summary.json", "--summary_json", "cannot write"],
    ),
    "summary_empty": Case(None, ["--summary_json", ""], ["--summary_json", "file name"]),
    "summary_trailing_slash": Case(
        None, ["--summary_json", "{tmp}/new/"], ["--summary_json", "file name"]
    ),
    "output_dir_is_a_file": Case(
        None, ["--output_dir", "{tmp}/bad.yaml"], ["bad.yaml", "--output_dir", "not a directory"]
    ),
    "output_dir_unwritable": Case(
        None, ["--output_dir", "/proc/no_such_dir/out"], ["--output_dir", "cannot write"]
    ),
    "summary_is_the_scenario_file": Case(
        walk("robot: {mass: 40.0}"),
        ["--summary_json", "{tmp}/bad.yaml"],
        ["bad.yaml", "--summary_json", "overwritten"],
    ),
    # App arguments.
    "missing_scenario_file": Case(
        None, ["--scenario_file"], ["--scenario_file", "expected one argument"]
    ),
    "unknown_flag": Case(None, ["--solver_name", "ipopt"], ["--solver_name", "unrecognized"]),
    "time_limit_not_a_number": Case(
        None, ["--time_limit", "soon"], ["--time_limit", "soon"], apps=("simulate",)
    ),
    "time_limit_nan": Case(
        None, ["--time_limit", "nan"], ["--time_limit", "nan"], apps=("simulate",)
    ),
    "time_limit_inf": Case(
        None, ["--time_limit", "inf"], ["--time_limit", "finite"], apps=("simulate",)
    ),
    "time_limit_negative": Case(
        None, ["--time_limit", "-1"], ["--time_limit", "outside"], apps=("simulate",)
    ),
}
