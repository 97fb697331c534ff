# Walk, jump, walk on flat ground (the gait of step_transition without the terrain
# step), with a backward push during the walk that makes the robot late by more than
# half a step when it reaches the planned jump. The MPC takes each step's gait from where
# the robot is along the plan, so it walks on and starts the flying trot where the plan
# starts it, not at the planned step count (reactive/mpc.py, Mpc.progress_step).
jump_after_push:
  gait:
    segments:
      - {kind: walking_trot, steps: 4, stance_duration: 0.5}
      - {kind: flying_trot, steps: 3, stance_duration: 0.4, aerial_duration: 0.3}
      - {kind: walking_trot, steps: 4, stance_duration: 0.5}
  task:
    start: [0.0, 0.0]
    target: [2.4, 0.0]
  # The MPC's push estimate off: it leans into the push, and the robot would not be
  # late enough at the jump to show the gait by progress.
  mpc:
    push_estimate: {gain: 0.0}
  simulation:
    plant: point_mass
    time_limit: 20.0
    pushes:
      - {steps: [1, 3], acceleration: [-1.0, 0.0, 0.0]}
