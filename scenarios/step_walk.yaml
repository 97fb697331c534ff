# step_transition's 0.23 m step climbed by walking only (round 19): the default CoM band
# (0.40-0.60 m over the support) lets a pair straddling the edge rise 0.115 m per step,
# so no flight is needed; where a jump is beyond the robot, the planner walks up.
step_walk:
  gait:
    segments:
      - {kind: walking_trot, steps: 11, stance_duration: 0.5}
  terrain:
    kind: step
    step_height: 0.23
    step_x: 1.2
    step_edge_margin: 0.05
  task:
    start: [0.0, 0.0]
    target: [2.4, 0.0]
