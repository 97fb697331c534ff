"""The robots `robot.model` can name: the built-in model and the quadrupeds of the
`example-robot-data` package (PyPI, an optional extra: `pip install
'drake_locomotion[robots]'`).

Each entry says where the URDF and SRDF lie in the package's share folder and how the
model names its legs: the three joints of each leg (hip ab/adduction, hip flexion, knee)
and the link at the end of the leg (the foot). Legs are listed in `LEG_NAMES` order
(front_left, front_right, hind_left, hind_right).
"""

from __future__ import annotations

from dataclasses import dataclass

BUILTIN = "builtin"


@dataclass(frozen=True)
class CatalogEntry:
    """Where a model's files are and how it names its legs."""

    # The URDF's robot name (the model instance's name in a plant).
    model_name: str
    # URDF path under the package's share/example-robot-data folder.
    urdf: str
    # SRDF path (its group_state "standing" gives the knees' bending direction).
    srdf: str
    # The model's prefix of each leg, in LEG_NAMES order.
    leg_prefixes: tuple[str, str, str, str]
    # Joint names of a leg with "{leg}" for the prefix: (hip_aa, hip_fe, knee).
    joint_patterns: tuple[str, str, str]
    # Name of a leg's last link (the foot), with "{leg}" for the prefix.
    foot_pattern: str


# Unitree naming: FL, FR, RL, RR; hip, thigh, calf; the foot link at the sphere centre.
_UNITREE = dict(
    leg_prefixes=("FL", "FR", "RL", "RR"),
    joint_patterns=("{leg}_hip_joint", "{leg}_thigh_joint", "{leg}_calf_joint"),
    foot_pattern="{leg}_foot",
)

CATALOG: dict[str, CatalogEntry] = {
    "go1": CatalogEntry(
        model_name="go1",
        urdf="robots/go1_description/urdf/go1.urdf",
        srdf="robots/go1_description/srdf/go1.srdf",
        **_UNITREE,
    ),
    "a1": CatalogEntry(
        model_name="a1",
        urdf="robots/a1_description/urdf/a1.urdf",
        srdf="robots/a1_description/srdf/a1.srdf",
        **_UNITREE,
    ),
    "anymal_c": CatalogEntry(
        model_name="anymal",
        urdf="robots/anymal_c_simple_description/urdf/anymal.urdf",
        srdf="robots/anymal_c_simple_description/srdf/anymal.srdf",
        leg_prefixes=("LF", "RF", "LH", "RH"),
        joint_patterns=("{leg}_HAA", "{leg}_HFE", "{leg}_KFE"),
        foot_pattern="{leg}_FOOT",
    ),
    "hyq": CatalogEntry(
        model_name="hyq",
        urdf="robots/hyq_description/robots/hyq_no_sensors.urdf",
        srdf="robots/hyq_description/srdf/hyq.srdf",
        leg_prefixes=("lf", "rf", "lh", "rh"),
        joint_patterns=("{leg}_haa_joint", "{leg}_hfe_joint", "{leg}_kfe_joint"),
        foot_pattern="{leg}_foot",
    ),
    "solo12": CatalogEntry(
        model_name="solo",
        urdf="robots/solo_description/robots/solo12.urdf",
        srdf="robots/solo_description/srdf/solo.srdf",
        leg_prefixes=("FL", "FR", "HL", "HR"),
        joint_patterns=("{leg}_HAA", "{leg}_HFE", "{leg}_KFE"),
        foot_pattern="{leg}_FOOT",
    ),
}

# The built-in model's instance name.
BUILTIN_MODEL_NAME = "quadruped"
# Every name robot.model accepts.
ROBOT_MODELS = (BUILTIN, *CATALOG)
