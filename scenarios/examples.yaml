# Reference scenarios for the schema: `Defaults` is every default; `OneOfEverything`
# sets every field once (tests load both and plan them briefly).
Defaults: {}
OneOfEverything:
  robot:
    mass: 40.0
    nominal_com_height: 0.54
    leg_length_min: 0.45
    leg_length_max: 0.60
    step_forward_min: -0.15
    step_forward_max: 0.35
    step_lateral_min: -0.10
    step_lateral_max: 0.10
    cop_forward_min: -0.05
    cop_forward_max: 0.05
    cop_lateral_min: -0.03
    cop_lateral_max: 0.03
    hip_half_length: 0.30
    hip_half_width: 0.15
    friction_coefficient: 0.8
    com_height_min: 0.40
    com_height_max: 0.60
    com_speed_max: 1.5
    com_acceleration_max: 15.0
  gait:
    segments:
      - {kind: walking_trot, steps: 2, stance_duration: 0.5, aerial_duration: 0.0}
      - {kind: flying_trot, steps: 2, stance_duration: 0.4, aerial_duration: 0.3}
      - {kind: pace, steps: 2, stance_duration: 0.5}
      - {kind: biped, steps: 2, stance_duration: 0.5}
  terrain:
    kind: height_map
    height: 0.0
    slope_angle_deg: 0.0
    slope_direction_deg: 0.0
    step_height: 0.0
    step_x: 1.0
    step_edge_margin: 0.05
    map_origin: [-1.0, -1.0]
    map_spacing: 0.5
    map_heights:
      - [0.0, 0.0, 0.0, 0.0, 0.0]
      - [0.0, 0.0, 0.0, 0.0, 0.0]
      - [0.0, 0.01, 0.02, 0.01, 0.0]
      - [0.0, 0.02, 0.03, 0.02, 0.0]
      - [0.0, 0.01, 0.02, 0.01, 0.0]
      - [0.0, 0.0, 0.0, 0.0, 0.0]
      - [0.0, 0.0, 0.0, 0.0, 0.0]
  obstacles:
    - {kind: vertical, center: [1.0, 0.45], radius: 0.1, security_radius: 0.05, known_to_planner: true}
    - {kind: horizontal, center: [1.5, 0.95], radius: 0.1, security_radius: 0.05, known_to_planner: false}
  obstacle_avoidance: {torso: false, torso_margin: 0.02, torso_sample_spacing: 0.1, torso_plan_margin: 0.0, torso_tube_rate: 0.1, torso_tube_max: 0.04}
  task:
    start: [0.0, 0.0]
    target: [2.0, 0.0]
    final_position_tolerance: 0.005
    final_velocity_tolerance: 0.05
    desired_speed: 0.0
  costs:
    forward_velocity: 1.0
    lateral_velocity: 1.0
    vertical_velocity: 1.0
    acceleration: 0.01
    cop: 1.0
    com_height: 50.0
  solver:
    name: sqp
    sqp: {max_iterations: 60, tolerance: 1.0e-6, kkt_tolerance: 1.0e-6, feasibility_tolerance: 1.0e-7, qp_solver: clarabel, qp_tolerance: 1.0e-8, regularization: 1.0e-6, hessian: augmented, augmentation: 100.0, elastic_weight: 1.0e+4, real_time: false, real_time_tolerance: 1.0e-3, real_time_horizon_tolerance: 0.1, verbose: false}
  planner:
    sample_interval: 0.05
  vector_field:
    convergence_speed: 0.3
    convergence_ratio: 1.0
    convergence_distance: 0.3
  mpc:
    horizon_steps: 3
    solver: {name: sqp, sqp: {max_iterations: 5, tolerance: 1.0e-4}}
    max_consecutive_failures: 3
    accept_violation: 1.0e-3
    terminal_weight: 2.0
  simulation:
    plant: point_mass
    pushes:
      - {steps: [1, 2], acceleration: [-0.3, 0.0, 0.0]}
      - {time_window: [3.0, 3.5], acceleration: [0.0, 0.3, 0.0]}
    time_limit: 10.0
    target_tolerance: 0.05
    stop_speed: 0.05
    multibody_time_step: 0.001
    swing_height: 0.08
    target_realtime_rate: 0.0
    visualizer_publish_period: 0.04
