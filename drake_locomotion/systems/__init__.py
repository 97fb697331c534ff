"""Drake LeafSystems of the closed loop (paper Sec. 4, Fig. 1), one per file; the
diagrams that wire them are in `drake_locomotion.diagrams`.

- `PointMassPlant`: the point mass of Eq. (1) plus a push, m c̈ = f + m g + m a_push.
- `PerturbationSource`: the pushes of the scenario as an acceleration over time;
  `MultibodyPerturbation`: a push as a force on the quadruped's torso.
- `VectorFieldSystem`: the vector field guidance of Eq. (22-25), halting and re-planning
  long-term when the CoM leaves the convergence space.
- `MpcSystem`: the receding-horizon program, solved at every control period; its
  output is the ground reaction force f = m (c̈ - g).
- `StateEstimator`: the point-mass state of the multibody quadruped.
- `QuadrupedController`: the whole-body controller realizing the MPC's force (its
  stance, flight and gains in `controller_stance`, `controller_flight`,
  `controller_gains`).
- `PlanSource`: a plan played back as MPC solutions (a stand-in for the MPC).
- `RobotPoser`: the quadruped's positions from the current plan, for viewers.
"""
