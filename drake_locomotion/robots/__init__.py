"""Robot models: the built-in quadruped and the real ones of `example-robot-data`, each
as a `RobotDescription` (description.py), and the point-mass parameters derived from a
model's kinematics (derive.py)."""
