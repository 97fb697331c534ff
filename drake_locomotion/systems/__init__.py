"""Drake LeafSystems of the reactive loop (paper Sec. 4, Fig. 1).

- `PointMassPlant`: the point mass of Eq. (1) plus a push, m c̈ = f + m g + m a_push.
- `PerturbationSource`: the pushes of the scenario as an acceleration over time.
- `VectorFieldSystem`: the vector field guidance of Eq. (22-25), halting and re-planning
  long-term when the CoM leaves the convergence space.
- `MpcSystem`: the receding-horizon program, solved at every control period; its
  output is the ground reaction force f = m (c̈ - g).

Wired together by `drake_locomotion.diagram.build_reactive_diagram`:
    PerturbationSource --disturbance_acceleration--> PointMassPlant
    PointMassPlant --com_state--> VectorFieldSystem --guidance--> MpcSystem
    PointMassPlant --com_state--> MpcSystem --force--> PointMassPlant
"""
