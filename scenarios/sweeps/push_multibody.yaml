# The same push question for the quadruped under full physics (discrete
# MultibodyPlant with contact, whole-body controller): magnitudes 1x to 5x the paper's
# 0.3 m/s² (the force is the robot's mass times it, on the torso), 8 directions, the
# push at the start and in the middle of step 2: 80 cases. A multibody case runs at
# about half real time, so the grid is coarser in phase than the point mass's.
push_multibody:
  base:
    scenario_file: scenarios/push_recovery.yaml
    scenario_name: push_recovery
    scenario_text: "{gait: {segments: [{kind: walking_trot, steps: 10, stance_duration: 0.5}]}, task: {target: [2.5, 0.0]}, simulation: {plant: multibody, time_limit: 10.0}}"
  push: {magnitude: 0.3, direction_deg: 0.0, step: 2, phase: 0.0, duration: 0.5}
  axes:
    - {path: push.magnitude, values: [0.3, 0.6, 0.9, 1.2, 1.5]}
    - {path: push.direction_deg, values: [0, 45, 90, 135, 180, 225, 270, 315]}
    - {path: push.phase, values: [0.0, 0.5]}
  case_timeout: 300.0
