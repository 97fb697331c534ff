# The paper's Fig. 7 walk (scenarios/walk_flat.yaml: 8 steps of a walking trot, 2.0 m,
# stance 0.5 s) scaled to each real robot (example-robot-data; pip install
# 'drake_locomotion[robots]'). Every robot field is derived from the model
# (drake_locomotion/robots/derive.py). With s = R / 0.6225 m, R the robot's leg reach
# (derive.py) over the built-in model's: distance 2.0 s m, stance 0.5 sqrt(s) s (equal
# Froude number), rounded to 0.05 s; swing height 0.08 s m.
go1:  # R 0.405 m, s 0.651
  robot: {model: go1}
  simulation: {swing_height: 0.05}
  gait:
    segments:
      - {kind: walking_trot, steps: 8, stance_duration: 0.4}
  task: {start: [0.0, 0.0], target: [1.3, 0.0]}
a1:  # R 0.380 m, s 0.610
  robot: {model: a1}
  simulation: {swing_height: 0.05}
  gait:
    segments:
      - {kind: walking_trot, steps: 8, stance_duration: 0.4}
  task: {start: [0.0, 0.0], target: [1.22, 0.0]}
anymal_c:  # R 0.631 m, s 1.013
  robot: {model: anymal_c}
  simulation: {swing_height: 0.08}
  gait:
    segments:
      - {kind: walking_trot, steps: 8, stance_duration: 0.5}
  task: {start: [0.0, 0.0], target: [2.03, 0.0]}
hyq:  # R 0.788 m, s 1.266
  robot: {model: hyq}
  simulation: {swing_height: 0.10}
  gait:
    segments:
      - {kind: walking_trot, steps: 8, stance_duration: 0.55}
  task: {start: [0.0, 0.0], target: [2.53, 0.0]}
solo12:  # R 0.336 m, s 0.540
  robot: {model: solo12}
  simulation: {swing_height: 0.045}
  gait:
    segments:
      - {kind: walking_trot, steps: 8, stance_duration: 0.35}
  task: {start: [0.0, 0.0], target: [1.08, 0.0]}
