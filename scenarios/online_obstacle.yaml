# The paper's Fig. 10 obstacle: a horizontal cylinder (axis along y) that the long-term
# plan does not know; only the MPC sees it, and the CoM ducks under it.
online_obstacle:
  gait:
    segments:
      - {kind: walking_trot, steps: 12, stance_duration: 0.5}
  obstacles:
    - {kind: horizontal, center: [1.5, 0.68], radius: 0.15, security_radius: 0.05, known_to_planner: false}
  task:
    start: [0.0, 0.0]
    target: [3.0, 0.0]
  simulation:
    plant: point_mass
    time_limit: 20.0
