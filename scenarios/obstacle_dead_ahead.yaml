# A vertical cylinder dead on the start-target line: the most common obstacle a user
# draws. The straight-line guess runs through its axis; the planner's detour guess goes
# round it on one side (and tries the other if that fails).
obstacle_dead_ahead:
  gait:
    segments:
      - {kind: walking_trot, steps: 14, stance_duration: 0.5}
  obstacles:
    - {kind: vertical, center: [1.25, 0.0], radius: 0.15, security_radius: 0.05}
  task:
    start: [0.0, 0.0]
    target: [2.5, 0.0]
