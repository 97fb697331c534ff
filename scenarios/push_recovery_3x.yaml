# push_recovery (the paper's Sec. 5.3) with pushes three times as strong (0.9 m/s²),
# without and with the MPC's online timing adaptation (scenario.MpcTiming,
# reactive/timing.py: the step in progress and the next step shortened or lengthened by
# whole samples when that scores better; beyond the paper). The pushes act on the
# nominal 0.5 s step clock, so both runs get the same ones.
push_recovery_3x:
  gait:
    segments:
      - {kind: walking_trot, steps: 30, stance_duration: 0.5}
  task:
    start: [0.0, 0.0]
    target: [6.0, 0.0]
  simulation:
    plant: point_mass
    time_limit: 40.0
    pushes:
      - {steps: [0, 2], acceleration: [-0.9, 0.0, 0.0]}
      - {steps: [9], acceleration: [0.0, 0.9, 0.0]}
      - {steps: [19], acceleration: [0.0, -0.9, 0.0]}
      - {steps: [29], acceleration: [0.9, 0.0, 0.0]}
      - {steps: [34, 35], acceleration: [-0.9, 0.0, 0.0]}
push_recovery_3x_timing:
  gait:
    segments:
      - {kind: walking_trot, steps: 30, stance_duration: 0.5}
  task:
    start: [0.0, 0.0]
    target: [6.0, 0.0]
  mpc:
    timing: {max_shorten_samples: 2, max_lengthen_samples: 2, min_improvement: 0.02}
  simulation:
    plant: point_mass
    time_limit: 40.0
    pushes:
      - {steps: [0, 2], acceleration: [-0.9, 0.0, 0.0]}
      - {steps: [9], acceleration: [0.0, 0.9, 0.0]}
      - {steps: [19], acceleration: [0.0, -0.9, 0.0]}
      - {steps: [29], acceleration: [0.9, 0.0, 0.0]}
      - {steps: [34, 35], acceleration: [-0.9, 0.0, 0.0]}
