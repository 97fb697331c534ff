# step_transition's 0.23 m step climbed by walking only (round 19): with the default CoM
# band (0.40-0.60 m over the support) a pair straddling the edge rises 0.115 m per step,
# so no flight is needed; where a jump is beyond the robot, the planner walks up.
# Under full physics two controller options (both off by default) hold it level: the
# swing foot's hold off the riser reads the measured foot (its PD lags the arc by up to
# 9 cm, and on the arc alone the front swing struck the edge's corner, rolling the torso
# 8.7°), and the straddle's pitch reference damps the torso's own pitch rate (the hind
# legs' lift onto the top pitched it 17.4° nose-up as a set point).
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
  simulation:
    swing_edge_measured: true
    straddle_pitch_time: 0.25
