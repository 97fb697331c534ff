# The paper's experiment (Fig. 12-13): walking trot to (3.5, 0.5) around a vertical
# cylinder centred at (1.0, 0.25).
obstacle_target:
  gait:
    segments:
      - {kind: walking_trot, steps: 16, stance_duration: 0.5}
  obstacles:
    - {kind: vertical, center: [1.0, 0.25], radius: 0.15, security_radius: 0.1}
  task:
    start: [0.0, 0.0]
    target: [3.5, 0.5]
