# The paper's Fig. 10 obstacle: a horizontal cylinder (axis along y) that the long-term
# plan does not know; only the MPC sees it, and the CoM ducks under it.
# Under full physics (simulation.plant multibody, obstacle_avoidance.torso auto) the
# body envelope is kept out too: its top under the bar's 0.53 m needs the CoM at
# <= 0.418 m with the envelope's own 3 cm margin (a level torso pitches a few degrees),
# below Eq. 9's r_low 0.45 m: the crouch takes r_low 0.40 m while the envelope is kept
# out (the knee bends far lower; the point mass keeps 0.45 m, its CoM ducks to 0.47 m).
online_obstacle:
  obstacle_avoidance: {torso_margin: 0.03, torso_leg_length_min: 0.40}
  gait:
    segments:
      - {kind: walking_trot, steps: 12, stance_duration: 0.5}
  obstacles:
    - {kind: horizontal, center: [1.5, 0.68], radius: 0.15, security_radius: 0.05, known_to_planner: false}
  task:
    start: [0.0, 0.0]
    target: [3.0, 0.0]
  simulation:
    plant: point_mass
    time_limit: 20.0
