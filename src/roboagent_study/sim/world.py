"""The kitchen at run time: one model copy + data, scene application, object placement.

Tasks, experts and the env all act on a ``KitchenWorld``; nothing reaches the simulation
through module globals.
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np

from . import kitchen
from .kitchen import OBJECTS, KitchenIds
from .robot import ARM_ACTUATORS, ARM_JOINTS, EE_SITE, FINGER_ACTUATORS, FINGER_JOINTS, FINGER_OPEN, HOME_QPOS
from .scenes import Scene

SUBSTEPS = 100          # 0.002 s physics steps per 5 Hz control step
FIXTURES = ("cabinet", "oven", "toaster", "wipe_area")


def yaw_quat(yaw: float) -> np.ndarray:
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


def quat_yaw(quat: np.ndarray) -> float:
    w, x, y, z = quat
    return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


class KitchenWorld:
    """A private copy of the kitchen model and its simulation state."""

    def __init__(self):
        self.model = copy.deepcopy(kitchen.kitchen_model())
        self.data = mujoco.MjData(self.model)
        self.ids = KitchenIds(self.model)
        m = self.model
        self.arm_qadr = np.array([self.ids.joint_qpos(j) for j in ARM_JOINTS])
        self.arm_dadr = np.array([self.ids.joint_dof(j) for j in ARM_JOINTS])
        self.finger_qadr = np.array([self.ids.joint_qpos(j) for j in FINGER_JOINTS])
        self.finger_dadr = np.array([self.ids.joint_dof(j) for j in FINGER_JOINTS])
        self.arm_act = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in ARM_ACTUATORS])
        self.finger_act = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in FINGER_ACTUATORS])
        self.arm_lo = m.actuator_ctrlrange[self.arm_act, 0].copy()
        self.arm_hi = m.actuator_ctrlrange[self.arm_act, 1].copy()
        self.ee_site = self.ids.site(EE_SITE)
        self._obj_body = {o: self.ids.body(o) for o in OBJECTS}
        self._obj_qadr = {o: self.ids.joint_qpos(f"{o}_free") for o in OBJECTS}
        self._obj_dadr = {o: self.ids.joint_dof(f"{o}_free") for o in OBJECTS}
        self._obj_geoms = {o: np.flatnonzero(m.geom_bodyid == b) for o, b in self._obj_body.items()}
        self._finger_bodies = np.array([self.ids.body("panda0_leftfinger"), self.ids.body("panda0_rightfinger")])
        self._geom_contype = m.geom_contype.copy()
        self._geom_conaff = m.geom_conaffinity.copy()
        self._geom_rgba = m.geom_rgba.copy()
        self._park_qpos = {o: m.qpos0[a:a + 7].copy() for o, a in self._obj_qadr.items()}
        self._fixture_body = {f: self.ids.body(f) for f in FIXTURES}
        self._fixture_pos0 = {f: m.body_pos[b].copy() for f, b in self._fixture_body.items()}
        self._geom = {n: self.ids.geom(n) for n in ("table", "wall", "wall_side")}
        self._lights = (self.ids.model.light("key_light").id, self.ids.model.light("fill_light").id)
        self._light_pos0 = m.light_pos[self._lights[0]].copy()
        self.placed: set[str] = set()
        self.scene: Scene | None = None
        self._ik = None

    @property
    def ik(self):
        """IK on this world's model (its own scratch data; the simulation is untouched)."""
        if self._ik is None:
            from .ik import ArmIK
            self._ik = ArmIK(self.model)
        return self._ik

    # --- scene ----------------------------------------------------------------------------
    def apply_scene(self, scene: Scene, table: str | None = None, wall: str | None = None,
                    light_scale: float = 1.0, light_offset=(0.0, 0.0)) -> None:
        """Materials, lighting and fixture placement of ``scene`` (optionally overridden); every
        object in its own colours."""
        m = self.model
        m.geom_rgba[:] = self._geom_rgba
        m.geom_matid[self._geom["table"]] = self.ids.material(table or scene.table)
        for g in ("wall", "wall_side"):
            m.geom_matid[self._geom[g]] = self.ids.material(wall or scene.wall)
        key = self._lights[0]
        intensity, lx, ly = scene.light
        m.light_diffuse[key] = np.clip(intensity * light_scale, 0.05, 1.0)
        m.light_pos[key] = self._light_pos0 + np.array([lx + light_offset[0], ly + light_offset[1], 0.0])
        for f, b in self._fixture_body.items():
            pos = self._fixture_pos0[f].copy()
            if scene.mirror and f in ("cabinet", "oven", "toaster"):
                pos[1] = -pos[1]
            dx, dy = scene.fixtures.get(f, (0.0, 0.0))
            m.body_pos[b] = pos + np.array([dx, dy, 0.0])
        self.scene = scene

    def shift_fixture(self, name: str, dx: float, dy: float) -> None:
        """Move a fixture from where the scene put it (a start-state variation; the next
        ``apply_scene`` puts it back)."""
        self.model.body_pos[self._fixture_body[name]] += np.array([dx, dy, 0.0])

    def recolour(self, obj: str, colours: dict) -> None:
        """Give ``obj``'s geoms new colours (``{geom name: rgba}``) until the next ``apply_scene``."""
        if obj not in self._obj_body:
            raise ValueError(f"unknown object {obj!r}; objects are {list(OBJECTS)}")
        for geom, rgba in colours.items():
            g = self.ids.geom(geom)
            if g < 0 or self.model.geom_bodyid[g] != self._obj_body[obj]:
                raise ValueError(f"{geom!r} is not a geom of {obj!r}")
            self.model.geom_rgba[g] = rgba

    def fixture_pos(self, name: str) -> np.ndarray:
        return self.model.body_pos[self._fixture_body[name]].copy()

    # --- robot ----------------------------------------------------------------------------
    def reset_robot(self, q=HOME_QPOS, gripper: float = 0.0) -> None:
        self.data.qpos[self.arm_qadr] = q
        self.data.qvel[self.arm_dadr] = 0.0
        self.data.qpos[self.finger_qadr] = FINGER_OPEN * (1.0 - gripper)
        self.data.qvel[self.finger_dadr] = 0.0
        self.set_ctrl(np.asarray(q, float), gripper)

    def set_ctrl(self, arm: np.ndarray, gripper: float) -> None:
        """Joint targets (clipped to the actuator ranges) and gripper command 0 = open, 1 = closed."""
        self.data.ctrl[self.arm_act] = np.clip(arm, self.arm_lo, self.arm_hi)
        self.data.ctrl[self.finger_act] = FINGER_OPEN * (1.0 - float(np.clip(gripper, 0.0, 1.0)))

    @property
    def qp_arm(self) -> np.ndarray:
        return self.data.qpos[self.arm_qadr].copy()

    @property
    def qv_arm(self) -> np.ndarray:
        return self.data.qvel[self.arm_dadr].copy()

    @property
    def gripper_opening(self) -> float:
        """Measured gripper opening, 1 = fully open, 0 = closed."""
        return float(self.data.qpos[self.finger_qadr].sum() / (2 * FINGER_OPEN))

    @property
    def gripper_velocity(self) -> float:
        return float(self.data.qvel[self.finger_dadr].sum() / (2 * FINGER_OPEN))

    @property
    def ee_pos(self) -> np.ndarray:
        return self.data.site_xpos[self.ee_site].copy()

    @property
    def ee_quat(self) -> np.ndarray:
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, self.data.site_xmat[self.ee_site])
        return q

    # --- objects --------------------------------------------------------------------------
    def park_all(self) -> None:
        """Start a fresh episode: every velocity, warm start and contact of the last one cleared
        (an episode's physics never depends on what ran before it), every object parked."""
        mujoco.mj_resetData(self.model, self.data)
        for o in OBJECTS:
            self.park(o)

    def park(self, name: str) -> None:
        """Move an object to its shelf spot, weightless and without contacts (costs no time)."""
        m, d = self.model, self.data
        a, v = self._obj_qadr[name], self._obj_dadr[name]
        d.qpos[a:a + 7] = self._park_qpos[name]
        d.qvel[v:v + 6] = 0.0
        m.body_gravcomp[self._obj_body[name]] = 1.0
        g = self._obj_geoms[name]
        m.geom_contype[g] = 0
        m.geom_conaffinity[g] = 0
        self.placed.discard(name)

    def place(self, name: str, pos, yaw: float = 0.0) -> None:
        """Put an object at ``pos`` (its base) with heading ``yaw``; it takes part in physics."""
        m, d = self.model, self.data
        if name not in self._obj_qadr:
            raise ValueError(f"unknown object {name!r}; objects are {list(OBJECTS)}")
        a, v = self._obj_qadr[name], self._obj_dadr[name]
        d.qpos[a:a + 3] = pos
        d.qpos[a + 3:a + 7] = yaw_quat(yaw)
        d.qvel[v:v + 6] = 0.0
        m.body_gravcomp[self._obj_body[name]] = 0.0
        g = self._obj_geoms[name]
        m.geom_contype[g] = self._geom_contype[g]
        m.geom_conaffinity[g] = self._geom_conaff[g]
        self.placed.add(name)

    def obj_pos(self, name: str) -> np.ndarray:
        a = self._obj_qadr[name]
        return self.data.qpos[a:a + 3].copy()

    def obj_quat(self, name: str) -> np.ndarray:
        a = self._obj_qadr[name]
        return self.data.qpos[a + 3:a + 7].copy()

    def obj_yaw(self, name: str) -> float:
        return quat_yaw(self.obj_quat(name))

    def obj_speed(self, name: str) -> float:
        v = self._obj_dadr[name]
        return float(np.linalg.norm(self.data.qvel[v:v + 3]))

    def obj_spin(self, name: str) -> float:
        """Angular speed (rad/s)."""
        v = self._obj_dadr[name]
        return float(np.linalg.norm(self.data.qvel[v + 3:v + 6]))

    def site_pos(self, name: str) -> np.ndarray:
        return self.data.site_xpos[self.ids.site(name)].copy()

    def joint(self, name: str) -> float:
        return float(self.data.qpos[self.ids.joint_qpos(name)])

    def joint_velocity(self, name: str) -> float:
        return float(self.data.qvel[self.ids.joint_dof(name)])

    def set_joint(self, name: str, value: float) -> None:
        self.data.qpos[self.ids.joint_qpos(name)] = value
        self.data.qvel[self.ids.joint_dof(name)] = 0.0

    def body_of_geom(self, geom: int) -> str:
        return self.model.body(self.model.geom_bodyid[geom]).name

    def _contact_bodies(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(geom1, geom2, body1, body2) of the current contacts, as arrays."""
        n = self.data.ncon
        g1 = self.data.contact.geom1[:n]
        g2 = self.data.contact.geom2[:n]
        return g1, g2, self.model.geom_bodyid[g1], self.model.geom_bodyid[g2]

    def _touching_bodies(self, obj: str) -> np.ndarray:
        _, _, b1, b2 = self._contact_bodies()
        b = self._obj_body[obj]
        return np.concatenate([b2[b1 == b], b1[b2 == b]])

    def touching_geom(self, obj: str, geom_name: str) -> bool:
        """Whether any geom of ``obj`` touches the named geom (e.g. the table top)."""
        g1, g2, b1, b2 = self._contact_bodies()
        b, g = self._obj_body[obj], self.ids.geom(geom_name)
        return bool(np.any(((g1 == g) & (b2 == b)) | ((g2 == g) & (b1 == b))))

    def held(self, obj: str) -> bool:
        """The object is pinched: both fingers touch it."""
        touched = self._touching_bodies(obj)
        return bool(np.isin(self._finger_bodies, touched).all())

    def touched_by_hand(self, obj: str) -> bool:
        """Either finger touches the object."""
        return bool(np.isin(self._finger_bodies, self._touching_bodies(obj)).any())

    # --- physics --------------------------------------------------------------------------
    def forward(self) -> None:
        mujoco.mj_forward(self.model, self.data)

    def step(self, n: int = SUBSTEPS) -> None:
        mujoco.mj_step(self.model, self.data, nstep=n)
