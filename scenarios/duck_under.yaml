# Walking trot under a horizontal cylinder (axis along y) whose security radius reaches
# down to 0.47 m: the CoM ducks below its nominal 0.54 m.
# Under full physics (simulation.plant multibody, obstacle_avoidance.torso auto) the
# body envelope is kept out too: its top under the bar's 0.52 m needs the CoM at
# <= 0.408 m with the envelope's own 3 cm margin (a level torso pitches a few degrees),
# below Eq. 9's r_low 0.45 m: the crouch takes r_low 0.40 m while the envelope is kept
# out (the knee bends far lower; the point mass keeps 0.45 m, its CoM ducks to 0.47 m).
duck_under:
  obstacle_avoidance: {torso_margin: 0.03, torso_leg_length_min: 0.40}
  gait:
    segments:
      - {kind: walking_trot, steps: 10, stance_duration: 0.5}
  obstacles:
    - {kind: horizontal, center: [1.2, 0.67], radius: 0.15, security_radius: 0.05}
  task:
    start: [0.0, 0.0]
    target: [2.4, 0.0]
