"""The point-mass plant: the generic model of the paper's Eq. (1) with a push.

    m c̈ = f + m g + m a_push

c is the CoM position in the world frame W [m], f the ground reaction force [N] (the
MPC's output), g = (0, 0, -9.81) m/s² and a_push the disturbance acceleration [m/s²] of
a `PerturbationSource`.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.containers import namedview
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_locomotion.point_mass import GRAVITY

# The plant's continuous state and its `com_state` output: position c (x, y, z) [m],
# then velocity ċ (vx, vy, vz) [m/s].
ComState = namedview("ComState", ["x", "y", "z", "vx", "vy", "vz"])


class PointMassPlant(LeafSystem):
    """Integrates Eq. (1) plus a push.

    Input ports:
        force (3): ground reaction force f [N].
        disturbance_acceleration (3): push acceleration a_push [m/s²].
    Output ports:
        com_state (6): (c, ċ) [m, m/s], the continuous state (no direct feedthrough).
    """

    def __init__(self, mass: float, initial_position=None, initial_velocity=None) -> None:
        """`mass` m [kg]; the default state is c = `initial_position` [m] and ċ =
        `initial_velocity` [m/s] (zeros when None)."""
        super().__init__()
        if not mass > 0.0:
            raise ValueError(f"mass must be positive, got {mass}")
        self._mass = float(mass)
        x0 = np.zeros(6)
        if initial_position is not None:
            x0[:3] = initial_position
        if initial_velocity is not None:
            x0[3:] = initial_velocity
        state_index = self.DeclareContinuousState(BasicVector(x0))
        self.force_input = self.DeclareVectorInputPort(name="force", size=3)
        self.disturbance_input = self.DeclareVectorInputPort(
            name="disturbance_acceleration", size=3
        )
        self.com_state_output = self.DeclareStateOutputPort(
            name="com_state", state_index=state_index
        )

    @property
    def mass(self) -> float:
        """The robot's mass m [kg]."""
        return self._mass

    def DoCalcTimeDerivatives(self, context, derivatives) -> None:
        x = ComState(context.get_continuous_state_vector().CopyToVector())
        f = self.force_input.Eval(context)
        a_push = self.disturbance_input.Eval(context)
        xdot = ComState(np.zeros(6))
        xdot[:3] = x[3:]
        # Eq. (1) plus the push: c̈ = f / m + g + a_push.
        xdot[3:] = f / self._mass + GRAVITY + a_push
        derivatives.get_mutable_vector().SetFromVector(xdot[:])
