# The walk -> jump transition of step_transition.yaml, not timed by hand: the gait says
# only "walking trot", and each step's aerial duration is free in [0, 0.3] s (beyond the
# paper, which sets the transition by hand; scenario.StepTiming). The robot's CoM may
# rise at most 0.10 m over its support (0.42-0.52 m), less than the 0.115 m that a pair
# straddling the edge rises per step, so walking cannot climb the 0.23 m step (planned
# with no flight, the program is infeasible) and the optimizer makes the steps at the
# edge fly. With the default 0.40-0.60 m range walking climbs it: step_emergent_wide.
# The band is 0.42-0.52 (not 0.48-0.58) because Eq. (8) measures a straddling pair's
# height from its mean foothold, 0.115 m above the lower ground: at 0.48 the straddle's
# CoM is at least 0.595 m above the hind foot, the leg's reach, and under full physics
# its take-off leaves early with no stroke left (docs/notes/full_physics.md, rounds
# 17-21). A step that flies flies at least 0.2 s (timing.flight_duration_min: the
# optimizer still picks which steps fly and for how long within [0.2, 0.3] s), and the
# controller keeps the straddle's pitch and holds a swing off the riser until the foot
# is above the top (step_walk's two options).
step_emergent:
  robot: {com_height_min: 0.42, com_height_max: 0.52, nominal_com_height: 0.50}
  gait:
    segments:
      - kind: walking_trot
        steps: 11
        stance_duration: 0.5
        timing:
          stance_duration: [0.3, 0.6]
          aerial_duration: [0.0, 0.3]
          flight_duration_min: 0.2
  terrain:
    kind: step
    step_height: 0.23
    step_x: 1.2
    step_edge_margin: 0.05
  task:
    start: [0.0, 0.0]
    target: [2.4, 0.0]
  simulation:
    swing_edge_measured: true
    straddle_pitch_time: 0.25
