# The walk -> jump transition of step_transition.yaml, not timed by hand: the gait says
# only "walking trot", and each step's aerial duration is free in [0, 0.3] s (beyond the
# paper, which sets the transition by hand; scenario.StepTiming). The robot's CoM may
# rise at most 0.10 m over its support (0.48-0.58 m), less than the 0.115 m that a pair
# straddling the edge rises per step, so walking cannot climb the 0.23 m step (planned
# with no flight, the program is infeasible) and the optimizer makes the steps at the
# edge fly. With the default 0.40-0.60 m range walking climbs it: step_emergent_wide.
step_emergent:
  robot: {com_height_min: 0.48, com_height_max: 0.58}
  gait:
    segments:
      - kind: walking_trot
        steps: 11
        stance_duration: 0.5
        timing: {stance_duration: [0.3, 0.6], aerial_duration: [0.0, 0.3]}
  terrain:
    kind: step
    step_height: 0.23
    step_x: 1.2
    step_edge_margin: 0.05
  task:
    start: [0.0, 0.0]
    target: [2.4, 0.0]
