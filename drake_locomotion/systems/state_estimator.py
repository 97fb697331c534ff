"""The point-mass state of the multibody quadruped, read from the plant's state."""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_locomotion.multibody_world import resolve_com_height_offset
from drake_locomotion.quadruped import robot_in_plant


class StateEstimator(LeafSystem):
    """The point-mass state of the multibody robot (exact: it reads the plant's state).

    Input ports:
        plant_state (nq + nv): the plant's state output.
    Output ports:
        com_state (6): c = p_WCcm + h ẑ and ċ = v_WCcm [m, m/s], h = com_height_offset
            (see `multibody_world`; 0 gives the true CoM).
        torso_pose (abstract RigidTransform): X_WB of the torso.
    """

    def __init__(self, plant: MultibodyPlant, *, com_height_offset: float | None = None):
        super().__init__()
        self._plant = plant
        self._context = plant.CreateDefaultContext()
        self._offset = resolve_com_height_offset(plant, com_height_offset)
        self._torso = robot_in_plant(plant).base
        n = plant.num_positions() + plant.num_velocities()
        self.plant_state_input = self.DeclareVectorInputPort(name="plant_state", size=n)
        self.com_state_output = self.DeclareVectorOutputPort(
            name="com_state",
            size=6,
            calc=self._calc_com_state,
            prerequisites_of_calc={self.all_input_ports_ticket()},
        )
        self.torso_pose_output = self.DeclareAbstractOutputPort(
            name="torso_pose",
            alloc=lambda: AbstractValue.Make(RigidTransform()),
            calc=self._calc_torso_pose,
            prerequisites_of_calc={self.all_input_ports_ticket()},
        )

    @property
    def com_height_offset(self) -> float:
        """h of c = p_WCcm + h ẑ [m]."""
        return self._offset

    def _update_context(self, context) -> None:
        self._plant.SetPositionsAndVelocities(self._context, self.plant_state_input.Eval(context))

    def _calc_com_state(self, context, output: BasicVector) -> None:
        self._update_context(context)
        p = self._plant.CalcCenterOfMassPositionInWorld(self._context)
        v = self._plant.CalcCenterOfMassTranslationalVelocityInWorld(self._context)
        out = output.get_mutable_value()
        out[:3] = p
        out[2] += self._offset
        out[3:] = v

    def _calc_torso_pose(self, context, output) -> None:
        self._update_context(context)
        output.set_value(self._plant.EvalBodyPoseInWorld(self._context, self._torso))
