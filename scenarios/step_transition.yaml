# The paper's Fig. 9: walking trot, then flying trot up a 0.23 m step, then walking
# again. The transition timing is written here (the paper sets it by hand too).
step_transition:
  gait:
    segments:
      - {kind: walking_trot, steps: 4, stance_duration: 0.5}
      - {kind: flying_trot, steps: 3, stance_duration: 0.4, aerial_duration: 0.3}
      - {kind: walking_trot, steps: 4, stance_duration: 0.5}
  terrain:
    kind: step
    step_height: 0.23
    step_x: 1.2
    step_edge_margin: 0.05
  task:
    start: [0.0, 0.0]
    target: [2.4, 0.0]
  # Under full physics (round 21): the MPC's warm start takes each foothold of its own
  # step in a horizon with a flight, and its terrain pieces from the plan's; a flight
  # falling below its horizon lowers the landing pair to its reach; the controller keeps
  # the straddle's pitch. Together they reach at 2 of 5 start offsets, the table's among
  # them, where the defaults reach at none (docs/notes/full_physics.md, round 21).
  mpc: {guess_foothold_of_step: true, step_pieces_from_plan: true}
  simulation: {landing_low_flight_margin: 0.03, straddle_pitch_time: 0.25}
