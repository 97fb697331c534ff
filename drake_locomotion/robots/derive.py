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
- nominal_com_height h: the base height of the robot's own standing posture (its SRDF
  group_state "standing", `RobotDescription.standing_base_height`; 0.54 m built in).
- leg_length_max and com_height_max: 0.964 R (0.60 m built in); leg_length_min
  0.833 h (0.45 m) and com_height_min 0.741 h (0.40 m); the IK reaching the lower leg
  bound is checked (it raises otherwise).
- the boxes as fractions of R, the built-in model's hand-set values over its R:
  step_forward [-0.241, 0.562] R ([-0.15, 0.35] m built in), step_lateral ±0.161 R
  (±0.10 m), cop_forward ±0.080 R (±0.05 m), cop_lateral ±0.048 R (±0.03 m).

So the built-in model's derived parameters are its hand-set defaults.
The other Robot fields (friction, speed and acceleration bounds) keep their defaults.
A field the scenario sets is never replaced (scenario.load_scenario).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from drake_locomotion.robots.description import load_description
from drake_locomotion.robots.kinematics import LegIk, add_quadruped, robot_in_plant

# The built-in model's leg reach R [m] (legs straight: 0.30 + 0.30 m and the foot
# sphere's 0.025 m); its hand-set parameters over R or over its nominal height 0.54 m
# give the ratios below.
BUILTIN_REACH = 0.6225
BUILTIN_NOMINAL = 0.54
LEG_MAX_RATIO = 0.60 / BUILTIN_REACH
LEG_MIN_RATIO = 0.45 / BUILTIN_NOMINAL
COM_MIN_RATIO = 0.40 / BUILTIN_NOMINAL
STEP_FORWARD_RATIOS = (-0.15 / BUILTIN_REACH, 0.35 / BUILTIN_REACH)
STEP_LATERAL_RATIO = 0.10 / BUILTIN_REACH
COP_FORWARD_RATIO = 0.05 / BUILTIN_REACH
COP_LATERAL_RATIO = 0.03 / BUILTIN_REACH
# Foot error below which a height counts as reached in the bisection [m].
REACH_TOLERANCE = 1e-3


@dataclass(frozen=True)
class DerivedRobot:
    """A robot's point-mass parameters and the figures they come from."""

    model: str
    # The Robot fields derived, name -> value (units of scenario.Robot).
    fields: dict
    # The reach R [m] and the horizontal reach x_r = sqrt(leg_length_max² - h²) at the
    # nominal height h [m].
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
    nominal = float(description.standing_base_height)
    leg_max = LEG_MAX_RATIO * reach
    leg_min = LEG_MIN_RATIO * nominal
    if not leg_min < nominal < leg_max:
        raise ValueError(f"{model}: standing height {nominal:.3f} m outside the leg's reach")
    if _feet_at(ik, leg_min, L, W)[1] > REACH_TOLERANCE:
        raise ValueError(f"{model}: the IK cannot reach the lower leg bound {leg_min:.3f} m")
    x_r = float(np.sqrt(leg_max**2 - nominal**2))
    fields = {
        "mass": mass,
        "nominal_com_height": nominal,
        "leg_length_min": leg_min,
        "leg_length_max": leg_max,
        "com_height_min": COM_MIN_RATIO * nominal,
        "com_height_max": leg_max,
        "hip_half_length": L,
        "hip_half_width": W,
        "step_forward_min": STEP_FORWARD_RATIOS[0] * reach,
        "step_forward_max": STEP_FORWARD_RATIOS[1] * reach,
        "step_lateral_min": -STEP_LATERAL_RATIO * reach,
        "step_lateral_max": STEP_LATERAL_RATIO * reach,
        "cop_forward_min": -COP_FORWARD_RATIO * reach,
        "cop_forward_max": COP_FORWARD_RATIO * reach,
        "cop_lateral_min": -COP_LATERAL_RATIO * reach,
        "cop_lateral_max": COP_LATERAL_RATIO * reach,
    }
    # Rounded to 0.1 mm (0.01 kg), so that a scenario dump reads cleanly.
    fields = {k: round(float(v), 4) for k, v in fields.items()}
    return DerivedRobot(model=model, fields=fields, reach=reach, horizontal_reach=x_r)


__all__ = ["DerivedRobot", "derive_robot"]
