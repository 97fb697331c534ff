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
