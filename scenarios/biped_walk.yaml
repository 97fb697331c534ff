# A bipedal walk: point support, no support-line constraint (Eq. 13 dropped).
biped_walk:
  gait:
    segments:
      - {kind: biped, steps: 8, stance_duration: 0.5}
  task:
    start: [0.0, 0.0]
    target: [2.0, 0.0]
