"""The point-mass parameters (`scenario.Robot`) of a robot, derived from its model.

The planners' point mass c stands at the base origin (the controller holds
c = p_WCcm + h ẑ with h the standing offset of the base above the true CoM), and a
foothold's pair of feet stands under the "hips" (±L, ±W) of the base frame, so the leg
vector r = c - p^f is the base-to-ground distance under a hip. From the model:

- mass m: the plant's total mass [kg].
- hip offsets L, W (`hip_half_length`, `hip_half_width`): the mean |x| and |y| of the four
  foot contact points in the base frame with every joint at zero (legs straight down),
  i.e. where a vertical leg stands [m].
- reach R: the largest height of the level base above flat ground at which the
  whole-body IK (`quadruped.LegIk`, joint limits included, pulled toward the SRDF's
  standing posture) still puts all four contact points at (±L, ±W) within 1 mm; found
  by bisection [m]. For the built-in model R = 0.6225 m (legs straight).
- heights, as fractions of R, the built-in model's hand-set values divided by its R:
  nominal_com_height 0.87 R (0.54 m built in), leg_length_max and com_height_max 0.96 R
  (0.60 m), leg_length_min 0.72 R (0.45 m), com_height_min 0.64 R (0.40 m); the IK
  reaching the lower bound is checked (it raises otherwise).
- the horizontal reach at the nominal height, x_r = sqrt(leg_length_max² -
  nominal_com_height²) (0.26 m built in), sets the boxes: step_forward [-0.58, 1.35] x_r,
  step_lateral ±0.38 x_r, cop_forward ±0.19 x_r, cop_lateral ±0.115 x_r (the built-in
  model's [-0.15, 0.35], ±0.10, ±0.05, ±0.03 m).

The other Robot fields (friction, speed and acceleration bounds) keep their defaults.
A field the scenario sets is never replaced (scenario.load_scenario).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from drake_locomotion.quadruped import LegIk, add_quadruped, robot_in_plant
from drake_locomotion.robots.description import load_description

# Heights as fractions of the reach R (the built-in model's values over its R, 0.6225 m).
NOMINAL_HEIGHT_RATIO = 0.87
LEG_MAX_RATIO = 0.96
LEG_MIN_RATIO = 0.72
COM_MIN_RATIO = 0.64
# Boxes as multiples of the horizontal reach x_r at the nominal height.
STEP_FORWARD_RATIOS = (-0.58, 1.35)
STEP_LATERAL_RATIO = 0.38
COP_FORWARD_RATIO = 0.19
COP_LATERAL_RATIO = 0.115
# Foot error below which a height counts as reached in the bisection [m].
REACH_TOLERANCE = 1e-3


@dataclass(frozen=True)
class DerivedRobot:
    """A robot's point-mass parameters and the figures they come from."""

    model: str
    # The Robot fields derived, name -> value (units of scenario.Robot).
    fields: dict
    # The reach R [m] and horizontal reach x_r at the nominal height [m].
    reach: float
    horizontal_reach: float


def _feet_at(ik: LegIk, height: float, L: float, W: float) -> tuple[np.ndarray, float]:
    feet = np.array([[L, W, 0.0], [L, -W, 0.0], [-L, W, 0.0], [-L, -W, 0.0]])
    ik.reset()
    q, errors = ik.solve_feet(np.array([0.0, 0.0, height]), 0.0, feet)
    plant = ik.plant
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    inside = bool(np.all(q >= lower - 1e-6) and np.all(q <= upper + 1e-6))
    return q, float(errors.max()) if inside else np.inf


@functools.cache
def derive_robot(model: str) -> DerivedRobot:
    """The derived point-mass parameters of `robot.model` `model` (see the module
    docstring). Raises ValueError when the IK cannot reach the leg's lower bound."""
    description = load_description(model)
    plant = MultibodyPlant(time_step=0.0)
    add_quadruped(plant, description=description)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    parts = robot_in_plant(plant, description)
    mass = float(plant.CalcTotalMass(context, [parts.model]))

    # Feet with every joint at zero, in the base frame (base at the origin, level).
    q = plant.GetPositions(context)
    start = parts.base.floating_positions_start()
    q[start : start + 7] = (1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    q[parts.q_index.ravel()] = 0.0
    plant.SetPositions(context, q)
    feet = np.array([plant.EvalBodyPoseInWorld(context, body).translation() for body in parts.feet])
    L = float(np.mean(np.abs(feet[:, 0])))
    W = float(np.mean(np.abs(feet[:, 1])))
    straight = float(-(feet[:, 2].min() - description.foot_radius))

    ik = LegIk(plant, description=description, tolerance=REACH_TOLERANCE)
    lo, hi = 0.5 * straight, straight
    if _feet_at(ik, lo, L, W)[1] > REACH_TOLERANCE:
        raise ValueError(f"{model}: the IK cannot stand the robot at {lo:.3f} m")
    for _ in range(18):
        mid = 0.5 * (lo + hi)
        if _feet_at(ik, mid, L, W)[1] <= REACH_TOLERANCE:
            lo = mid
        else:
            hi = mid
    reach = lo
    nominal = NOMINAL_HEIGHT_RATIO * reach
    leg_max = LEG_MAX_RATIO * reach
    leg_min = LEG_MIN_RATIO * reach
    if _feet_at(ik, leg_min, L, W)[1] > REACH_TOLERANCE:
        raise ValueError(f"{model}: the IK cannot reach the lower leg bound {leg_min:.3f} m")
    x_r = float(np.sqrt(leg_max**2 - nominal**2))
    fields = {
        "mass": mass,
        "nominal_com_height": nominal,
        "leg_length_min": leg_min,
        "leg_length_max": leg_max,
        "com_height_min": COM_MIN_RATIO * reach,
        "com_height_max": leg_max,
        "hip_half_length": L,
        "hip_half_width": W,
        "step_forward_min": STEP_FORWARD_RATIOS[0] * x_r,
        "step_forward_max": STEP_FORWARD_RATIOS[1] * x_r,
        "step_lateral_min": -STEP_LATERAL_RATIO * x_r,
        "step_lateral_max": STEP_LATERAL_RATIO * x_r,
        "cop_forward_min": -COP_FORWARD_RATIO * x_r,
        "cop_forward_max": COP_FORWARD_RATIO * x_r,
        "cop_lateral_min": -COP_LATERAL_RATIO * x_r,
        "cop_lateral_max": COP_LATERAL_RATIO * x_r,
    }
    # Rounded to 0.1 mm (0.01 kg), so that a scenario dump reads cleanly.
    fields = {k: round(float(v), 4) for k, v in fields.items()}
    return DerivedRobot(model=model, fields=fields, reach=reach, horizontal_reach=x_r)


__all__ = ["DerivedRobot", "derive_robot"]
