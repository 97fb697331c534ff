# Walking trot under a horizontal cylinder (axis along y) whose security radius reaches
# down to 0.58 m: above the CoM's nominal 0.54 m, so the CoM point alone (Eq. 16) would
# walk under it upright, but below the torso's top (0.54 + 0.075 m, the box of
# models/quadruped.urdf). With obstacle_avoidance.torso the torso box is kept clear of it
# at every knot, and the robot ducks.
duck_under_torso:
  gait:
    segments:
      - {kind: walking_trot, steps: 10, stance_duration: 0.5}
  obstacles:
    - {kind: horizontal, center: [1.2, 0.78], radius: 0.15, security_radius: 0.05}
  obstacle_avoidance:
    torso: true
  task:
    start: [0.0, 0.0]
    target: [2.4, 0.0]
