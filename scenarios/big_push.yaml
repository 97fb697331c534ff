# A lateral push that drives the CoM out of the convergence space (|ε| > d): the robot
# halts, re-plans long-term from where it stands, and still reaches the target (paper,
# end of Sec. 4). The space is narrow here (d = 6 cm) so that a push the point mass can
# still absorb within its CoP box and lateral step bounds leaves it. The paper's MPC,
# without the push estimate (mpc.push_estimate): with it the robot leans into the push
# and stays within the 6 cm.
big_push:
  gait:
    segments:
      - {kind: walking_trot, steps: 12, stance_duration: 0.5}
  task:
    start: [0.0, 0.0]
    target: [3.0, 0.0]
  vector_field:
    convergence_distance: 0.06
  mpc:
    push_estimate: {gain: 0.0}
  simulation:
    plant: point_mass
    time_limit: 30.0
    pushes:
      - {steps: [2], acceleration: [0.0, 0.4, 0.0]}
