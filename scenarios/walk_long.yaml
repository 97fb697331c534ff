# A 30-step walking trot (15 s) from (0, 0) to (6.0, 0): the long-term plan of the
# paper's push-recovery experiment (Sec. 5.3, Fig. 10-11), without pushes.
walk_long:
  gait:
    segments:
      - {kind: walking_trot, steps: 30, stance_duration: 0.5}
  task:
    start: [0.0, 0.0]
    target: [6.0, 0.0]
