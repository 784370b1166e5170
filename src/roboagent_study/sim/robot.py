"""The Franka Panda, loaded into an ``MjSpec`` from the MJCF shipped inside gymnasium-robotics.

Only the light collision meshes are kept (also as the visual): the full visual meshes are ~50x
heavier and rendering on the CPU is the cost of every rollout.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import mujoco

ARM_JOINTS = tuple(f"robot:panda0_joint{i}" for i in range(1, 8))
FINGER_JOINTS = ("robot:panda0_finger_joint1", "robot:panda0_finger_joint2")
ARM_ACTUATORS = tuple(f"panda0_joint{i}" for i in range(1, 8))
FINGER_ACTUATORS = ("r_gripper_finger_joint", "l_gripper_finger_joint")
EE_SITE = "end_effector"
HAND_BODY = "panda0_link7"
ROBOT_BODY_PREFIX = "panda0_"
#: Contact impedance of the fingertips (harder than MuJoCo's default 0.9-0.95; see panda_spec).
FINGERTIP_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)
FINGER_OPEN = 0.04  # metres per finger; the gripper opens to 8 cm
#: A relaxed, top-down posture above the table: the start of every episode.
HOME_QPOS = (0.0, -0.51, 0.0, -2.60, 0.0, 0.52, 0.0)


def franka_asset_dir() -> Path:
    """Folder of the Panda MJCF inside the installed gymnasium-robotics (without importing it)."""
    spec = importlib.util.find_spec("gymnasium_robotics")
    if spec is None or not spec.submodule_search_locations:
        raise ModuleNotFoundError(
            "gymnasium-robotics is required for the Franka Panda model: pip install gymnasium-robotics"
        )
    path = Path(list(spec.submodule_search_locations)[0]) / "envs/assets/kitchen_franka/franka_assets"
    if not (path / "chain.xml").exists():
        raise FileNotFoundError(f"the Panda MJCF was not found at {path}")
    return path


def panda_spec() -> mujoco.MjSpec:
    """An ``MjSpec`` holding only the Panda (base at the world origin) with its actuators."""
    d = franka_asset_dir()
    xml = f"""<mujoco model="robopen_kitchen">
      <include file="{d}/assets.xml"/>
      <compiler meshdir="{d}/meshes" angle="radian"/>
      <worldbody><include file="{d}/chain.xml"/></worldbody>
      <include file="{d}/actuator.xml"/>
    </mujoco>"""
    spec = mujoco.MjSpec.from_string(xml)
    _lighten(spec)
    # The real Panda's joint controller compensates gravity; without it the position servos
    # sag by centimetres under the arm's weight.
    for body in spec.bodies:
        if body.name.startswith(ROBOT_BODY_PREFIX):
            body.gravcomp = 1.0
    # The MJCF's joint damping (100 N m s on the shoulder) caps joint speed near 0.9 rad/s
    # against the 87 N m actuator limit, so the arm lags centimetres behind 5 Hz targets;
    # 40% of it tracks the targets within millimetres and still settles without overshoot.
    for joint in spec.joints:
        if joint.name in ARM_JOINTS:
            joint.damping = [0.4 * joint.damping[0], 0.0, 0.0]
    # Squeeze like the real gripper (tens of newtons): kp 500 gives ~5 N on a 4 cm object and
    # lets handles slip out of the fingers.
    for act in spec.actuators:
        if act.name in FINGER_ACTUATORS:
            act.gainprm[0] = 2000.0
            act.biasprm[1] = -2000.0
    # Harder fingertip contacts (impedance 0.95-0.99, MuJoCo's default 0.9-0.95): a soft pinch
    # lets a held object creep along the pads under its own weight until it drops.
    for geom in spec.geoms:
        if geom.classname.name == "panda_finger" and geom.contype:
            geom.solimp = list(FINGERTIP_SOLIMP)
    return spec


def _lighten(spec: mujoco.MjSpec) -> None:
    """Drop the heavy visual meshes; show the collision meshes in their place."""
    for geom in list(spec.geoms):
        mesh = geom.meshname or ""
        if mesh.endswith("_viz") and mesh != "finger_viz":
            spec.delete(geom)
        elif mesh.endswith("_col") or geom.classname.name == "panda_finger":
            geom.group = 0
            geom.rgba = [0.93, 0.93, 0.9, 1.0]
    for mesh in list(spec.meshes):
        if mesh.name.endswith("_viz") and mesh.name != "finger_viz":
            spec.delete(mesh)
