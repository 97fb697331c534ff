# The paper's experiment (Fig. 12-13): walking trot to (3.5, 0.5) around a vertical
# cylinder centred at (1.0, 0.25).
obstacle_target:
  # Under multibody (the body envelope kept out) the long-term plan keeps the envelope
  # 4 cm farther from the post than the MPC does: lagging round its corner the robot
  # then no longer meets the MPC's rows (18 failed periods without).
  obstacle_avoidance: {torso_plan_margin: 0.04}
  gait:
    segments:
      - {kind: walking_trot, steps: 16, stance_duration: 0.5}
  obstacles:
    - {kind: vertical, center: [1.0, 0.25], radius: 0.15, security_radius: 0.1}
  task:
    start: [0.0, 0.0]
    target: [3.5, 0.5]
