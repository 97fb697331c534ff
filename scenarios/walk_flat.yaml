# The paper's Fig. 7 case: walking trot on flat ground from (0, 0) to (2.0, 0),
# T_step = 0.5 s, nominal CoM height 0.54 m.
walk_flat:
  gait:
    segments:
      - {kind: walking_trot, steps: 8, stance_duration: 0.5}
  task:
    start: [0.0, 0.0]
    target: [2.0, 0.0]
