# Walking trot under a horizontal cylinder (axis along y) whose security radius reaches
# down to 0.47 m: the CoM ducks below its nominal 0.54 m.
duck_under:
  gait:
    segments:
      - {kind: walking_trot, steps: 10, stance_duration: 0.5}
  obstacles:
    - {kind: horizontal, center: [1.2, 0.67], radius: 0.15, security_radius: 0.05}
  task:
    start: [0.0, 0.0]
    target: [2.4, 0.0]
