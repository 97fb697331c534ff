# The paper's Sec. 5.3 (Fig. 10-11): a 30-step walking trot with pushes of 0.3 m/s² on
# the CoM during steps 1-3, 10, 20, 30 and 35-36 (1-based in the paper; 0-based here,
# on the nominal step clock of 0.5 s). Signs: backward in steps 1-3 as the paper says;
# the others alternate in x and y (our reading of Fig. 11's +/- marks).
push_recovery:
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
      - {steps: [0, 2], acceleration: [-0.3, 0.0, 0.0]}
      - {steps: [9], acceleration: [0.0, 0.3, 0.0]}
      - {steps: [19], acceleration: [0.0, -0.3, 0.0]}
      - {steps: [29], acceleration: [0.3, 0.0, 0.0]}
      - {steps: [34, 35], acceleration: [-0.3, 0.0, 0.0]}
