# The same push question for the quadruped under full physics (discrete
# MultibodyPlant with contact, whole-body controller; the push is the robot's mass
# times the acceleration, as a force on the torso): magnitudes 1x, 3x and 5x the
# paper's 0.3 m/s², 8 directions, the push at the start of step 2 and lasting one step:
# 24 cases. A multibody case runs at about half real time (12 s of wall time for this
# 10-step walk on a quiet machine), so the grid is coarser than the point mass's.
push_multibody:
  base:
    scenario_file: scenarios/push_recovery.yaml
    scenario_name: push_recovery
    scenario_text: "{gait: {segments: [{kind: walking_trot, steps: 10, stance_duration: 0.5}]}, task: {target: [2.5, 0.0]}, simulation: {plant: multibody, time_limit: 10.0}}"
  push: {magnitude: 0.3, direction_deg: 0.0, step: 2, phase: 0.0, duration: 0.5}
  axes:
    - {path: push.magnitude, values: [0.3, 0.9, 1.5]}
    - {path: push.direction_deg, values: [0, 45, 90, 135, 180, 225, 270, 315]}
  case_timeout: 600.0
