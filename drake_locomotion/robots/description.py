"""A robot as the rest of the package sees it: which model to parse, and how to find its
base, its legs (three joints each) and its feet in the parsed plant.

`load_description(model)` gives the `RobotDescription` of `robot.model`: the built-in
URDF (drake_locomotion/models/quadruped.urdf) or a quadruped of `example-robot-data`.

Loading a real robot, its URDF is parsed by Drake as it is, with these changes made to
the text first (the first three named in `RobotDescription.notes`):

1. Collision geometry: every `<collision>` of the model is dropped and each foot gets one
   sphere, on a massless link `<foot link>_contact` welded to the foot link at the
   sphere's centre. Only the feet collide, as on the built-in model. The sphere is the
   foot link's own collision sphere where it has one (go1, a1, anymal_c, hyq); solo12's
   collision meshes are `.stl`, which Drake's convex hull refuses (it takes .obj, .vtk,
   .gltf), so its foot sphere is fitted to the foot's STL: centred on the mesh's bounding
   box, radius half the box's extent along the leg's swing direction (x).
2. Visual geometry is kept: the live viewer and the HTML replay show the robot's own
   meshes. Drake's Meshcat draws .obj, .gltf and .dae meshes but not .stl, so solo12's
   .stl visuals are converted once to .obj (same vertices and triangles) in a cache
   folder (`mesh_cache_dir()`) and the URDF points at the copies.
3. Actuators: a model with no `<transmission>` (a1, anymal_c, solo12) gets one actuator
   per leg joint after parsing, its effort limit the joint's `<limit effort>` [N·m].
4. A material name defined twice with different colours is renamed (Drake refuses it).
5. The package URIs `package://example-robot-data/...` resolve through the package map:
   the name `example-robot-data` is mapped to the wheel's share/example-robot-data.

The standing posture of a real robot is its SRDF's group_state "standing" (the joints;
it fixes the knees' bending direction) with the base level at the height that puts the
lowest foot on z = 0.
"""

from __future__ import annotations

import functools
import os
import struct
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

from drake_locomotion.robots.catalog import BUILTIN, BUILTIN_MODEL_NAME, CATALOG, ROBOT_MODELS

# Name of the PyPI package (and of the ROS package in its URIs) holding the real models.
EXAMPLE_ROBOT_DATA = "example-robot-data"
# The extra that installs it.
INSTALL_HINT = "pip install 'drake_locomotion[robots]' (or pip install example-robot-data)"
# The built-in model's ROS package and URL.
BUILTIN_PACKAGE = "drake_locomotion_models"
BUILTIN_URL = f"package://{BUILTIN_PACKAGE}/quadruped.urdf"
# Legs, in the order of every (…, 4, …) array of the package.
LEG_NAMES = ("front_left", "front_right", "hind_left", "hind_right")


class RobotUnavailable(Exception):
    """A real robot was asked for without `example-robot-data` installed."""


@dataclass(frozen=True)
class RobotDescription:
    """How to load one robot and where its legs are (names as the model spells them)."""

    # The robot.model name: builtin, go1, a1, anymal_c, hyq, solo12.
    model: str
    # Name of the model instance in the plant (the URDF's robot name).
    model_name: str
    # The floating base body (its frame is the torso frame B).
    base_body: str
    # Joint names of each leg, (hip_aa, hip_fe, knee), legs in LEG_NAMES order.
    leg_joints: tuple[tuple[str, str, str], ...]
    # Body of each foot whose origin is the foot sphere's centre, LEG_NAMES order.
    foot_bodies: tuple[str, ...]
    # Foot sphere radius [m] (the smallest of the four where they differ).
    foot_radius: float
    # Standing joint angles (hip_aa, hip_fe, knee) of each leg [rad], LEG_NAMES order.
    standing_joints: tuple[tuple[float, float, float], ...]
    # Height of the base above flat ground in that standing posture [m].
    standing_base_height: float
    # URDF text to parse (real robots: edited as the module docstring says); empty for
    # the built-in model, parsed from its package URL.
    urdf_text: str = ""
    # Package name -> folder registered with the parser.
    package_paths: tuple[tuple[str, str], ...] = ()
    # Effort limit of each leg joint to add an actuator for, (joint, [N·m]); empty when
    # the URDF declares its transmissions.
    added_actuators: tuple[tuple[str, float], ...] = ()
    # What loading changed in the model, one sentence each.
    notes: tuple[str, ...] = field(default_factory=tuple)

    def joint_names(self) -> list[str]:
        """The twelve leg joints, leg by leg in LEG_NAMES order."""
        return [name for leg in self.leg_joints for name in leg]

    def add_to_plant(
        self, plant: MultibodyPlant, parser: Parser | None = None
    ) -> ModelInstanceIndex:
        """Parses the robot into `plant` (not finalized) with its packages registered,
        adds the missing actuators and sets the default standing posture."""
        if parser is None:
            parser = Parser(plant)
        package_map = parser.package_map()
        if self.model == BUILTIN:
            if not package_map.Contains(BUILTIN_PACKAGE):
                package_map.AddPackageXml(str(builtin_models_dir() / "package.xml"))
            (model,) = parser.AddModelsFromUrl(BUILTIN_URL)
        else:
            for name, path in self.package_paths:
                if not package_map.Contains(name):
                    package_map.Add(name, path)
            (model,) = parser.AddModelsFromString(self.urdf_text, "urdf")
        for joint_name, effort in self.added_actuators:
            joint = plant.GetJointByName(joint_name, model)
            plant.AddJointActuator(f"{joint_name}_actuator", joint, effort)
        for names, angles in zip(self.leg_joints, self.standing_joints):
            for name, angle in zip(names, angles):
                plant.GetJointByName(name, model).set_default_angle(angle)
        plant.SetDefaultFloatingBaseBodyPose(
            plant.GetBodyByName(self.base_body, model),
            RigidTransform([0.0, 0.0, self.standing_base_height]),
        )
        return model


def example_robot_data_share() -> Path:
    """The wheel's share/example-robot-data folder; raises RobotUnavailable naming what to
    install when the package is missing."""
    import importlib.metadata

    try:
        dist = importlib.metadata.distribution(EXAMPLE_ROBOT_DATA)
    except importlib.metadata.PackageNotFoundError:
        raise RobotUnavailable(f"{EXAMPLE_ROBOT_DATA} is not installed: {INSTALL_HINT}") from None
    for f in dist.files or ():
        parts = Path(str(f)).parts
        if "share" in parts and EXAMPLE_ROBOT_DATA in parts and parts[-1] == "package.xml":
            return Path(dist.locate_file(f)).parent
    raise RobotUnavailable(f"{EXAMPLE_ROBOT_DATA} has no share/{EXAMPLE_ROBOT_DATA} folder")


def robots_available() -> bool:
    """Whether `example-robot-data` is installed."""
    try:
        example_robot_data_share()
    except RobotUnavailable:
        return False
    return True


@functools.cache
def load_description(model: str) -> RobotDescription:
    """The RobotDescription of `robot.model` `model`; raises RobotUnavailable (real robot,
    package missing) or ValueError (unknown name)."""
    if model == BUILTIN:
        return _builtin_description()
    if model not in CATALOG:
        raise ValueError(
            f"unknown robot model '{model}' (expected one of {', '.join(ROBOT_MODELS)})"
        )
    return _real_description(model, example_robot_data_share())


def builtin_models_dir() -> Path:
    """The folder holding package.xml and quadruped.urdf of the built-in model."""
    return Path(__file__).resolve().parent.parent / "models"


def builtin_leg_geometry() -> tuple[np.ndarray, float, float, float]:
    """Hip offsets p_BH (4, 3) [m], upper and lower leg lengths [m] and foot radius [m] of
    the built-in model, as written in its URDF."""
    root = ET.parse(builtin_models_dir() / "quadruped.urdf").getroot()
    joints = {j.get("name"): j for j in root.findall("joint")}

    def xyz(joint_name: str) -> np.ndarray:
        return np.array([float(v) for v in joints[joint_name].find("origin").get("xyz").split()])

    hips = np.array([xyz(f"{leg}_hip_aa") for leg in LEG_NAMES])
    upper = float(-xyz(f"{LEG_NAMES[0]}_knee")[2])
    lower = float(-xyz(f"{LEG_NAMES[0]}_foot_fixed")[2])
    links = {link.get("name"): link for link in root.findall("link")}
    sphere = links[f"{LEG_NAMES[0]}_foot"].find("collision/geometry/sphere")
    return hips, upper, lower, float(sphere.get("radius"))


def planar_leg_angles(hip_height: float, upper: float, lower: float) -> tuple[float, float]:
    """(hip_fe, knee) [rad] of a planar two-link leg (links `upper`, `lower` [m], straight
    down at zero) whose end lies `hip_height` [m] straight below the hip, knee bent
    backward (knee < 0)."""
    cos_knee = (hip_height**2 - upper**2 - lower**2) / (2 * upper * lower)
    if not -1.0 <= cos_knee <= 1.0:
        raise ValueError(f"hip height {hip_height} m is out of the leg's reach")
    knee = -float(np.arccos(cos_knee))
    # End at angle (hip_fe + knee) below the thigh's line; straight down needs
    # l1 sin(hip_fe) + l2 sin(hip_fe + knee) = 0.
    hip_fe = float(np.arctan2(-lower * np.sin(knee), upper + lower * np.cos(knee)))
    return hip_fe, knee


# Standing hip height of the built-in model [m] (the paper's nominal CoM height).
BUILTIN_STANDING_HEIGHT = 0.54


def plant_description(plant: MultibodyPlant) -> RobotDescription:
    """The RobotDescription of the (one) robot in `plant`, found by its model instance
    name."""
    names = {
        plant.GetModelInstanceName(ModelInstanceIndex(i))
        for i in range(plant.num_model_instances())
    }
    if BUILTIN_MODEL_NAME in names:
        return load_description(BUILTIN)
    for key, entry in CATALOG.items():
        if entry.model_name in names:
            return load_description(key)
    raise ValueError(f"no known robot in the plant (model instances: {sorted(names)})")


def _builtin_description() -> RobotDescription:
    _hips, upper, lower, radius = builtin_leg_geometry()
    hip_fe, knee = planar_leg_angles(BUILTIN_STANDING_HEIGHT - radius, upper, lower)
    return RobotDescription(
        model=BUILTIN,
        model_name=BUILTIN_MODEL_NAME,
        base_body="torso",
        leg_joints=tuple((f"{leg}_hip_aa", f"{leg}_hip_fe", f"{leg}_knee") for leg in LEG_NAMES),
        foot_bodies=tuple(f"{leg}_foot" for leg in LEG_NAMES),
        foot_radius=radius,
        standing_joints=((0.0, hip_fe, knee),) * 4,
        standing_base_height=BUILTIN_STANDING_HEIGHT,
    )


def _read_stl_vertices(path: Path) -> np.ndarray:
    """Vertices of an STL mesh (binary or ASCII), shape (n, 3) [mesh units]."""
    data = path.read_bytes()
    if data[:5] == b"solid" and b"facet" in data[:400] and b"vertex" in data:
        text = data.decode("ascii", errors="replace")
        rows = [
            line.split()[1:4] for line in text.splitlines() if line.strip().startswith("vertex")
        ]
        return np.array(rows, dtype=float)
    (n,) = struct.unpack("<I", data[80:84])
    record = np.dtype([("normal", "<3f4"), ("v", "<9f4"), ("attr", "<u2")])
    return np.frombuffer(data[84 : 84 + 50 * n], dtype=record)["v"].reshape(-1, 3).astype(float)


def _xyz(element, name: str = "xyz") -> np.ndarray:
    origin = element.find("origin") if element is not None else None
    if origin is None or origin.get(name) is None:
        return np.zeros(3)
    return np.array([float(v) for v in origin.get(name).split()])


def _foot_sphere(link, share: Path) -> tuple[np.ndarray, float, str]:
    """(centre in the foot link [m], radius [m], how it was found) of a foot link."""
    for collision in link.findall("collision"):
        sphere = collision.find("geometry/sphere")
        if sphere is not None:
            return _xyz(collision), float(sphere.get("radius")), "its collision sphere"
    for collision in link.findall("collision"):
        mesh = collision.find("geometry/mesh")
        if mesh is None:
            continue
        uri = mesh.get("filename")
        prefix = f"package://{EXAMPLE_ROBOT_DATA}/"
        if not uri.startswith(prefix):
            continue
        scale = np.array([float(v) for v in (mesh.get("scale") or "1 1 1").split()])
        vertices = _read_stl_vertices(share / uri[len(prefix) :]) * scale
        lo, hi = vertices.min(axis=0), vertices.max(axis=0)
        centre = _xyz(collision) + 0.5 * (lo + hi)
        return centre, 0.5 * float(hi[0] - lo[0]), f"fitted to {Path(uri).name}"
    raise ValueError(f"foot link '{link.get('name')}' has no collision sphere or mesh")


def mesh_cache_dir() -> Path:
    """Where the .obj copies of .stl visual meshes are written:
    $XDG_CACHE_HOME/drake_locomotion/meshes (default ~/.cache/...)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "drake_locomotion" / "meshes"


def _obj_copy_of_stl(stl: Path, relative: str) -> Path:
    """An .obj file holding the triangles of `stl`, written once (atomically) under
    `mesh_cache_dir()`; returns its path."""
    target = mesh_cache_dir() / Path(relative).with_suffix(".obj")
    if target.is_file() and target.stat().st_mtime >= stl.stat().st_mtime:
        return target
    vertices = _read_stl_vertices(stl)
    lines = [f"v {x:.7g} {y:.7g} {z:.7g}" for x, y, z in vertices]
    lines += [f"f {3 * k + 1} {3 * k + 2} {3 * k + 3}" for k in range(len(vertices) // 3)]
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.NamedTemporaryFile("w", dir=target.parent, suffix=".tmp", delete=False) as f:
        f.write("\n".join(lines) + "\n")
    os.replace(f.name, target)
    return target


def _srdf_standing(path: Path) -> dict[str, float]:
    root = ET.parse(path).getroot()
    for state in root.findall("group_state"):
        if state.get("name") == "standing":
            return {
                j.get("name"): float(j.get("value"))
                for j in state.findall("joint")
                if len(j.get("value").split()) == 1
            }
    raise ValueError(f"{path.name} has no group_state 'standing'")


def _real_description(model: str, share: Path) -> RobotDescription:
    entry = CATALOG[model]
    root = ET.parse(share / entry.urdf).getroot()
    links = {link.get("name"): link for link in root.findall("link")}
    joints = {joint.get("name"): joint for joint in root.findall("joint")}
    leg_joints = tuple(
        tuple(pattern.format(leg=prefix) for pattern in entry.joint_patterns)
        for prefix in entry.leg_prefixes
    )
    foot_links = [entry.foot_pattern.format(leg=prefix) for prefix in entry.leg_prefixes]
    notes = []

    # 1. Only the feet collide: one sphere per foot on a welded massless link.
    spheres = [_foot_sphere(links[name], share) for name in foot_links]
    for link in links.values():
        for collision in link.findall("collision"):
            link.remove(collision)
    contact_bodies = []
    for name, (centre, radius, _how) in zip(foot_links, spheres):
        contact = f"{name}_contact"
        contact_bodies.append(contact)
        new_link = ET.SubElement(root, "link", name=contact)
        collision = ET.SubElement(new_link, "collision")
        ET.SubElement(collision, "origin", xyz="0 0 0", rpy="0 0 0")
        geometry = ET.SubElement(collision, "geometry")
        ET.SubElement(geometry, "sphere", radius=f"{radius:.6g}")
        joint = ET.SubElement(root, "joint", name=f"{contact}_weld", type="fixed")
        ET.SubElement(joint, "parent", link=name)
        ET.SubElement(joint, "child", link=contact)
        ET.SubElement(joint, "origin", xyz=" ".join(f"{v:.6g}" for v in centre), rpy="0 0 0")
    # 2. Visual .stl meshes (which Drake's Meshcat does not draw) as .obj copies.
    prefix = f"package://{EXAMPLE_ROBOT_DATA}/"
    converted = 0
    for mesh in root.iter("mesh"):
        uri = mesh.get("filename", "")
        if uri.lower().endswith(".stl") and uri.startswith(prefix):
            relative = uri[len(prefix) :]
            mesh.set("filename", _obj_copy_of_stl(share / relative, relative).as_uri())
            converted += 1
    if converted:
        notes.append(
            f"visual: {converted} .stl meshes drawn from .obj copies (Meshcat draws no .stl)"
        )
    # A material name defined twice with two colours (hyq's "black") is refused by
    # Drake's parser once the plant has a SceneGraph: the second one gets its own name.
    defined: dict[str, str] = {}
    for material in root.iter("material"):
        name = material.get("name")
        if name is None or len(material) == 0:
            continue
        content = ET.tostring(material, encoding="unicode").strip()
        if defined.setdefault(name, content) != content:
            material.set("name", f"{name}_{len(defined)}")
            defined[material.get("name")] = content
    how = sorted({s[2] for s in spheres})
    radius = min(s[1] for s in spheres)
    notes.append(
        "collision: the model's collision geometry is dropped; each foot is a sphere of"
        f" radius {radius:.4f} m ({', '.join(how)})"
    )
    # 3. Actuators where the URDF declares none.
    added: tuple[tuple[str, float], ...] = ()
    if not root.findall("transmission"):
        added = tuple(
            (name, float(joints[name].find("limit").get("effort")))
            for leg in leg_joints
            for name in leg
        )
        notes.append("actuators: none declared; one per leg joint, effort from <limit effort>")

    standing = _srdf_standing(share / entry.srdf)
    # Level the standing posture's hips: the SRDF's hip ab/adduction splays the legs
    # sideways (anymal, hyq, solo12); the feet stand under the hips with it at zero.
    standing_joints = tuple((0.0, standing[hfe], standing[kfe]) for (_haa, hfe, kfe) in leg_joints)
    urdf_text = ET.tostring(root, encoding="unicode")
    description = RobotDescription(
        model=model,
        model_name=entry.model_name,
        base_body=_root_link(root),
        leg_joints=leg_joints,
        foot_bodies=tuple(contact_bodies),
        foot_radius=radius,
        standing_joints=standing_joints,
        standing_base_height=1.0,
        urdf_text=urdf_text,
        package_paths=((EXAMPLE_ROBOT_DATA, str(share)),),
        added_actuators=added,
        notes=tuple(notes),
    )
    return _with_standing_height(description)


def _root_link(root) -> str:
    children = {j.find("child").get("link") for j in root.findall("joint")}
    roots = [link.get("name") for link in root.findall("link") if link.get("name") not in children]
    if len(roots) != 1:
        raise ValueError(f"expected one root link, found {roots}")
    return roots[0]


def _with_standing_height(description: RobotDescription) -> RobotDescription:
    """`description` with standing_base_height set so that the lowest foot sphere of the
    standing posture touches z = 0."""
    import dataclasses

    plant = MultibodyPlant(time_step=0.0)
    description.add_to_plant(plant)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    model = plant.GetModelInstanceByName(description.model_name)
    lowest = min(
        plant.EvalBodyPoseInWorld(context, plant.GetBodyByName(name, model)).translation()[2]
        for name in description.foot_bodies
    )
    height = 1.0 - (lowest - description.foot_radius)
    return dataclasses.replace(description, standing_base_height=float(height))


__all__ = [
    "EXAMPLE_ROBOT_DATA",
    "INSTALL_HINT",
    "RobotDescription",
    "RobotUnavailable",
    "example_robot_data_share",
    "load_description",
    "plant_description",
    "robots_available",
]
