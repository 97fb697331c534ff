# A lateral push strong enough to drive the CoM past the convergence space (|ε| > d):
# the robot halts, re-plans long-term from where it stands, and still reaches the
# target (paper, end of Sec. 4).
big_push:
  gait:
    segments:
      - {kind: walking_trot, steps: 12, stance_duration: 0.5}
  task:
    start: [0.0, 0.0]
    target: [3.0, 0.0]
  vector_field:
    convergence_distance: 0.2
  simulation:
    plant: point_mass
    time_limit: 30.0
    pushes:
      - {time_window: [2.0, 2.6], acceleration: [0.0, 2.5, 0.0]}
