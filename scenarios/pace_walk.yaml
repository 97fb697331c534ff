# A pace: the support line r_trot runs along the same-side feet.
pace_walk:
  gait:
    segments:
      - {kind: pace, steps: 8, stance_duration: 0.5}
  task:
    start: [0.0, 0.0]
    target: [2.0, 0.0]
