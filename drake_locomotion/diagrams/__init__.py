"""Diagram builders (no run loop here: `drake_locomotion.simulation.run` runs them).

- `reactive_planner`: the vector field and the MPC, the pushes and the run's loggers,
  shared by both plants;
- `point_mass`: the loop on the point mass of Eq. (1);
- `multibody`: the loop on the quadruped as a MultibodyPlant with contact.
"""
