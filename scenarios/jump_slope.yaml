# The paper's Fig. 8: flying trot (support 0.4 s + aerial 0.3 s, Table 1) on a slope
# from (0, 0) to (2.5, 0).
jump_slope:
  gait:
    segments:
      - {kind: flying_trot, steps: 9, stance_duration: 0.4, aerial_duration: 0.3}
  terrain:
    kind: slope
    slope_angle_deg: 5.0
    slope_direction_deg: 0.0
  task:
    start: [0.0, 0.0]
    target: [2.5, 0.0]
