# duck_under_torso's cylinder, unknown to the long-term planner (online_obstacle's way):
# the long-term plan walks upright, and only the MPC sees the cylinder; with
# obstacle_avoidance.torso its rows keep the torso box clear, and the robot ducks.
online_duck_torso:
  gait:
    segments:
      - {kind: walking_trot, steps: 12, stance_duration: 0.5}
  obstacles:
    - {kind: horizontal, center: [1.5, 0.78], radius: 0.15, security_radius: 0.05, known_to_planner: false}
  obstacle_avoidance:
    torso: true
  task:
    start: [0.0, 0.0]
    target: [3.0, 0.0]
  simulation:
    plant: point_mass
    time_limit: 20.0
