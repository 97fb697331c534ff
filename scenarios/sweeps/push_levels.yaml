# Push success per level (issue 11): one push of 1x, 2x, 3x and 5x the paper's
# 0.3 m/s², lasting 1, 2 or 3 steps (0.5-1.5 s), from 6 horizontal directions spread
# around the robot (30° apart from the path's axes), starting in step 2 of push_recovery
# shortened to a 10-step walk: 72 cases. Success is the scenario's: target reached
# within 5 cm and stopped before the time limit (10 s, twice the plan's 5 s); a run that
# cannot recover must end by then, halted or given up, never by thrashing.
push_levels:
  base:
    scenario_file: scenarios/push_recovery.yaml
    scenario_name: push_recovery
    scenario_text: "{gait: {segments: [{kind: walking_trot, steps: 10, stance_duration: 0.5}]}, task: {target: [2.5, 0.0]}, simulation: {time_limit: 10.0}}"
  push: {magnitude: 0.3, direction_deg: 0.0, step: 2, phase: 0.0, duration: 0.5}
  axes:
    - {path: push.magnitude, values: [0.3, 0.6, 0.9, 1.5]}
    - {path: push.duration, values: [0.5, 1.0, 1.5]}
    - {path: push.direction_deg, values: [30, 90, 150, 210, 270, 330]}
  case_timeout: 900.0
