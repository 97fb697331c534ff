# The paper's push question over a grid (issue 14): how hard a push, from which
# direction and at which moment of a step does the point-mass robot (vector field + MPC)
# still reach its target? Magnitudes 1x to 5x the paper's 0.3 m/s², 8 directions, the
# push starting at 5 phases of step 2 (0-based) and lasting one step (0.5 s): 200 cases.
#
# The base is push_recovery shortened to a 10-step walk to (2.5, 0): the full 30-step
# run takes about 30 s of simulated time per case, and one push in step 2 tests the
# same recovery (the robot has 7 planned steps left to get back onto the path and stop).
# Its own pushes are replaced by the sweep's. case_timeout only guards against a hung
# case: a failing case can take minutes on a loaded machine (120 s timed out some).
push_point_mass:
  base:
    scenario_file: scenarios/push_recovery.yaml
    scenario_name: push_recovery
    scenario_text: "{gait: {segments: [{kind: walking_trot, steps: 10, stance_duration: 0.5}]}, task: {target: [2.5, 0.0]}, simulation: {time_limit: 10.0}}"
  push: {magnitude: 0.3, direction_deg: 0.0, step: 2, phase: 0.0, duration: 0.5}
  axes:
    - {path: push.magnitude, values: [0.3, 0.6, 0.9, 1.2, 1.5]}
    - {path: push.direction_deg, values: [0, 45, 90, 135, 180, 225, 270, 315]}
    - {path: push.phase, values: [0.0, 0.2, 0.4, 0.6, 0.8]}
  case_timeout: 900.0
