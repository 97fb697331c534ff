# walk_flat with every step's stance duration a decision variable in [0.3, 0.7] s
# (beyond the paper, whose durations are inputs; scenario.StepTiming).
walk_flat_free:
  gait:
    segments:
      - kind: walking_trot
        steps: 8
        stance_duration: 0.5
        timing: {stance_duration: [0.3, 0.7]}
  task:
    start: [0.0, 0.0]
    target: [2.0, 0.0]

# The same 2 m trot with the stance and the aerial duration of every step free
# (aerial in [0, 0.2] s): the optimizer may make any step fly.
trot_free:
  gait:
    segments:
      - kind: walking_trot
        steps: 8
        stance_duration: 0.5
        timing: {stance_duration: [0.3, 0.7], aerial_duration: [0.0, 0.2]}
  task:
    start: [0.0, 0.0]
    target: [2.0, 0.0]
