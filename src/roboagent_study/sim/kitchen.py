"""The RoboPen kitchen, built programmatically with ``MjSpec``.

Top view (metres, robot base at the origin facing +x, +y is the robot's left)::

          y=+0.5  toaster          drawer cabinet (slides along y)
                  (0.32, 0.50)     (0.55, 0.25)
    robot  ---->   wipe area        free table      (x 0.3 - 0.5)
    (0,0)          (0.30, 0.0)
          y=-0.3                    toaster oven, opening faces the robot, flap door
                                    hinged at the bottom   (0.70, -0.30)

One model holds every fixture and object of every task. Objects a task does not use are
parked on a shelf out of every camera's view; the scene (textures, lighting, furniture
placement, distractors) is changed at reset through model fields, so one compiled model and
one renderer serve every task, scene and level.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .robot import FINGERTIP_SOLIMP, panda_spec

BOX = mujoco.mjtGeom.mjGEOM_BOX
CYL = mujoco.mjtGeom.mjGEOM_CYLINDER
CAP = mujoco.mjtGeom.mjGEOM_CAPSULE
SPH = mujoco.mjtGeom.mjGEOM_SPHERE
PLANE = mujoco.mjtGeom.mjGEOM_PLANE

#: Where unused objects wait: a shelf behind the wall, seen by no camera.
PARK_ORIGIN = np.array([-2.5, 0.0, 0.0])

# Fixture dimensions (half sizes where noted) shared by tasks and experts.
DRAWER_TRAVEL = 0.17          # drawer joint range is [-travel, +travel], 0 = closed
DRAWER_HALF = (0.10, 0.13, 0.035)   # tray outer half size (x, y, wall height / 2)
OVEN_HALF = (0.13, 0.19, 0.13)       # oven outer half size
OVEN_DOOR_OPEN = 1.45                # hinge range [0, 1.45] rad, 0 = closed
TOASTER_TRAVEL = 0.045               # plunger travel (m)
WIPE_HALF = (0.05, 0.13)             # counter area to wipe, half size (x, y)

#: Gripper below the end-effector site: the fingertips are this far under it (measured).
FINGERTIP_DEPTH = 0.051
#: How each object is held: (grasp site, gripper pitch, yaw offset from the object's heading).
#: The fingers close along the object's local y; the bowl is held by its lug with the hand
#: leaning back along the lug, so the bowl can go deep into the oven while the arm stays out.
GRASPS = {
    "bowl": ("bowl_grasp", 0.6, np.pi),   # fingers point at the bowl, the hand leans away
    "butter": ("butter_grasp", 0.0, 0.0),
    "towel": ("towel_grasp", 0.0, 0.0),
    "jar_lid": ("jar_lid_grasp", 0.0, 0.0),
    "mug_lid": ("mug_lid_grasp", 0.0, 0.0),
    "teabag": ("teabag_grasp", 0.0, 0.0),
    "cup": ("cup_grasp", 0.0, 0.0),
    "banana": ("banana_grasp", 0.0, 0.0),
    "watermelon": ("watermelon_grasp", 0.0, 0.0),
    "toast": ("toast_grasp", 0.6, 0.0),
    "pot": ("pot_grasp", 0.6, np.pi),
    "sponge": ("sponge_grasp", 0.0, 0.0),
}
#: Held-out (L3) objects built as another object's shape in a new appearance: name -> that object.
SHAPE_OF = {"pot": "bowl", "sponge": "towel"}


def shape(obj: str) -> str:
    """The object whose shape ``obj`` has (itself for most objects)."""
    return SHAPE_OF.get(obj, obj)

#: Free objects: name -> colour. Their shapes are built in ``_add_objects``.
OBJECTS = (
    "bowl", "plate", "butter", "towel", "jar", "jar_lid", "mug", "mug_lid", "teabag", "cup",
    # held-out appearances (L3) and the plasticity task's object
    "banana", "watermelon", "toast", "pot", "sponge",
    # distractors: d_train_* appear in training scenes, d_new_* only at L2
    "d_train_0", "d_train_1", "d_new_0", "d_new_1", "d_new_2", "d_new_3",
)

#: Table / wall / floor looks. ``train`` ones appear in training scenes, ``new`` ones only at
#: L2 / L4 (unseen backgrounds).
SURFACE_MATERIALS = {
    "table_wood": ("train", "checker", (0.55, 0.38, 0.22), (0.50, 0.34, 0.19)),
    "table_white": ("train", "flat", (0.85, 0.85, 0.82), None),
    "table_grey": ("train", "checker", (0.45, 0.46, 0.48), (0.40, 0.41, 0.43)),
    "table_beige": ("train", "flat", (0.80, 0.72, 0.58), None),
    "wall_cream": ("train", "flat", (0.90, 0.88, 0.80), None),
    "wall_blue": ("train", "flat", (0.60, 0.70, 0.82), None),
    "wall_tiles": ("train", "checker", (0.92, 0.92, 0.92), (0.80, 0.82, 0.85)),
    "floor_dark": ("train", "checker", (0.25, 0.22, 0.20), (0.30, 0.27, 0.24)),
    # unseen (L2, L4)
    "new_table_red": ("new", "checker", (0.62, 0.18, 0.15), (0.70, 0.25, 0.20)),
    "new_table_green": ("new", "flat", (0.25, 0.50, 0.30), None),
    "new_table_stripes": ("new", "stripes", (0.20, 0.22, 0.55), (0.85, 0.80, 0.30)),
    "new_wall_purple": ("new", "flat", (0.50, 0.35, 0.60), None),
    "new_wall_tiles": ("new", "checker", (0.20, 0.55, 0.60), (0.95, 0.95, 0.95)),
}


@dataclass(frozen=True)
class KitchenIds:
    """Model indices the env, tasks and experts use (resolved once after compilation)."""

    model: mujoco.MjModel

    def body(self, name: str) -> int:
        return mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)

    def site(self, name: str) -> int:
        return mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, name)

    def geom(self, name: str) -> int:
        return mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, name)

    def joint_qpos(self, name: str) -> int:
        jid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, name)
        return int(self.model.jnt_qposadr[jid])

    def joint_dof(self, name: str) -> int:
        jid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, name)
        return int(self.model.jnt_dofadr[jid])

    def material(self, name: str) -> int:
        return mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_MATERIAL, name)


def _lookat_quat(pos, target, up=(0.0, 0.0, 1.0)) -> list[float]:
    """Camera quaternion (MuJoCo looks along -z, y up) looking from ``pos`` at ``target``."""
    fwd = np.asarray(target, float) - np.asarray(pos, float)
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, up)
    right /= np.linalg.norm(right)
    cam_up = np.cross(right, fwd)
    rot = np.stack([right, cam_up, -fwd], axis=1)  # columns: camera x, y, z in world
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rot.flatten())
    return quat.tolist()


def _geom(body, name, gtype, size, pos=(0, 0, 0), rgba=None, material=None, mass=None,
          contype=1, conaffinity=1, friction=None, quat=None, group=0):
    g = body.add_geom()
    if name:
        g.name = name
    g.type = gtype
    g.size = list(size) + [0.0] * (3 - len(size))
    g.pos = list(pos)
    if quat is not None:
        g.quat = list(quat)
    if rgba is not None:
        g.rgba = list(rgba)
    if material is not None:
        g.material = material
    if mass is not None:
        g.mass = mass
    if friction is not None:
        g.friction = list(friction)
    g.contype, g.conaffinity, g.group = contype, conaffinity, group
    return g


def _visual(body, name, gtype, size, pos=(0, 0, 0), rgba=None, material=None, quat=None):
    """A geom that is only seen, never touched (and carries no mass)."""
    return _geom(body, name, gtype, size, pos, rgba, material, mass=0.0, contype=0,
                 conaffinity=0, quat=quat)


def _materials(spec: mujoco.MjSpec) -> None:
    for name, (_, kind, rgb1, rgb2) in SURFACE_MATERIALS.items():
        mat = spec.add_material()
        mat.name = name
        if kind == "flat":
            mat.rgba = list(rgb1) + [1.0]
            continue
        tex = spec.add_texture()
        tex.name = f"tex_{name}"
        tex.type = mujoco.mjtTexture.mjTEXTURE_2D
        tex.builtin = (mujoco.mjtBuiltin.mjBUILTIN_CHECKER if kind == "checker"
                       else mujoco.mjtBuiltin.mjBUILTIN_GRADIENT)
        tex.rgb1, tex.rgb2 = list(rgb1), list(rgb2)
        tex.width = tex.height = 64
        textures = [""] * int(mujoco.mjtTextureRole.mjNTEXROLE)
        textures[int(mujoco.mjtTextureRole.mjTEXROLE_RGB)] = tex.name
        mat.textures = textures
        mat.texrepeat = [8.0, 8.0] if kind == "checker" else [1.0, 6.0]
        mat.texuniform = kind == "checker"


def _add_room(spec: mujoco.MjSpec) -> None:
    wb = spec.worldbody
    _geom(wb, "table", BOX, (0.75, 0.85, 0.02), pos=(0.4, 0.0, -0.02), material="table_wood")
    _visual(wb, "floor", PLANE, (3, 3, 0.1), pos=(0, 0, -0.75), material="floor_dark")
    _visual(wb, "wall", BOX, (0.02, 1.5, 1.0), pos=(1.2, 0.0, 0.2), material="wall_cream")
    _visual(wb, "wall_side", BOX, (1.5, 0.02, 1.0), pos=(0.4, 1.05, 0.2), material="wall_cream")
    # The parking shelf for unused objects (behind the robot, outside every view).
    _geom(wb, "park_shelf", BOX, (0.3, 1.4, 0.02), pos=tuple(PARK_ORIGIN + [0, 0, -0.02]),
          rgba=(0.3, 0.3, 0.3, 1))
    wipe = wb.add_body()
    wipe.name = "wipe_area"
    wipe.pos = [0.30, 0.0, 0.0]
    _visual(wipe, "wipe_area_geom", BOX, (WIPE_HALF[0], WIPE_HALF[1], 0.0008), pos=(0, 0, 0.0008),
            rgba=(0.55, 0.50, 0.35, 1))
    site = wipe.add_site()
    site.name = "wipe_area"


def _add_drawer(spec: mujoco.MjSpec) -> None:
    hx, hy, hz = DRAWER_HALF
    cab = spec.worldbody.add_body()
    cab.name = "cabinet"
    cab.pos = [0.55, 0.25, 0.0]
    wood = (0.62, 0.45, 0.30, 1)
    # Housing: a shelf board on a back panel, open at both ends so the drawer slides either way.
    _geom(cab, "cabinet_top", BOX, (0.07, hy + 0.01, 0.008), pos=(0.03, 0, 0.13), rgba=wood)
    _geom(cab, "cabinet_back", BOX, (0.008, hy + 0.01, 0.069), pos=(hx + 0.02, 0, 0.069), rgba=wood)
    drawer = cab.add_body()
    drawer.name = "drawer"
    j = drawer.add_joint()
    j.name = "drawer_slide"
    j.type = mujoco.mjtJoint.mjJNT_SLIDE
    j.axis = [0, 1, 0]
    j.range = [-DRAWER_TRAVEL, DRAWER_TRAVEL]
    j.damping = [8.0, 0.0, 0.0]
    j.frictionloss = 1.0
    j.armature = 0.2
    col = (0.80, 0.80, 0.76, 1)
    _geom(drawer, "drawer_bottom", BOX, (hx, hy, 0.006), pos=(0, 0, 0.012), rgba=col, mass=0.4)
    _geom(drawer, "drawer_front", BOX, (0.006, hy, hz), pos=(-hx + 0.006, 0, hz + 0.006), rgba=col, mass=0.1)
    _geom(drawer, "drawer_rear", BOX, (0.006, hy, hz), pos=(hx - 0.006, 0, hz + 0.006), rgba=col, mass=0.1)
    for side, sy in (("l", 1), ("r", -1)):
        _geom(drawer, f"drawer_end_{side}", BOX, (hx, 0.006, hz), pos=(0, sy * (hy - 0.006), hz + 0.006),
              rgba=col, mass=0.1)
    _geom(drawer, "drawer_handle", BOX, (0.018, 0.022, 0.014), pos=(-hx - 0.018, 0, 0.05),
          rgba=(0.2, 0.2, 0.22, 1), mass=0.05)
    s = drawer.add_site()
    s.name = "drawer_handle"
    s.pos = [-hx - 0.018, 0, 0.05]
    s = drawer.add_site()
    s.name = "drawer_bed"
    s.pos = [0, 0, 0.018]


def _add_oven(spec: mujoco.MjSpec) -> None:
    hx, hy, hz = OVEN_HALF
    oven = spec.worldbody.add_body()
    oven.name = "oven"
    oven.pos = [0.70, -0.30, 0.0]
    shell = (0.25, 0.25, 0.27, 1)
    t = 0.012
    _geom(oven, "oven_floor", BOX, (hx, hy, t), pos=(0, 0, t), rgba=shell)
    _geom(oven, "oven_top", BOX, (hx, hy, t), pos=(0, 0, 2 * hz - t), rgba=shell)
    _geom(oven, "oven_back", BOX, (t, hy, hz), pos=(hx - t, 0, hz), rgba=shell)
    for side, sy in (("l", 1), ("r", -1)):
        _geom(oven, f"oven_wall_{side}", BOX, (hx, t, hz), pos=(0, sy * (hy - t), hz), rgba=shell)
    # The tray (rack) a bowl slides onto.
    _geom(oven, "oven_tray", BOX, (hx - 0.03, hy - 0.03, 0.004), pos=(0.0, 0, 0.04),
          rgba=(0.6, 0.6, 0.62, 1))
    s = oven.add_site()
    s.name = "oven_cavity"
    s.pos = [0.02, 0, 0.044]
    door = oven.add_body()
    door.name = "oven_door"
    door.pos = [-hx, 0, 2 * t]
    j = door.add_joint()
    j.name = "oven_door_hinge"
    j.type = mujoco.mjtJoint.mjJNT_HINGE
    j.axis = [0, -1, 0]   # positive angle swings the top towards the robot
    j.range = [0, OVEN_DOOR_OPEN]
    j.damping = [0.3, 0.0, 0.0]
    j.frictionloss = 1.6  # holds the door against gravity wherever it is left
    j.armature = 0.02
    door_h = 2 * hz - 2 * t
    _geom(door, "oven_door", BOX, (0.008, hy, door_h / 2), pos=(-0.008, 0, door_h / 2),
          rgba=(0.12, 0.12, 0.14, 1), mass=0.3)
    _visual(door, "oven_window", BOX, (0.001, hy * 0.7, door_h * 0.3), pos=(-0.0165, 0, door_h * 0.5),
            rgba=(0.35, 0.22, 0.10, 1))
    # The handle: a thin post above the door's top edge carrying a knob on a pivot (axis y). The
    # hand holds the knob and keeps its orientation while the door swings; the post is narrower
    # than the gap between the fingers, so the fingertips pass on both sides of it.
    _geom(door, "oven_door_post", BOX, (0.006, 0.006, 0.03), pos=(-0.008, 0, door_h + 0.03),
          rgba=(0.75, 0.75, 0.78, 1), mass=0.01)
    knob = door.add_body()
    knob.name = "oven_door_tab"
    knob.pos = [-0.008, 0, door_h + 0.06]
    tj = knob.add_joint()
    tj.name = "oven_door_tab_hinge"
    tj.type = mujoco.mjtJoint.mjJNT_HINGE
    tj.axis = [0, -1, 0]
    tj.range = [-1.7, 1.7]
    tj.stiffness = [0.02, 0.0, 0.0]
    tj.damping = [0.01, 0.0, 0.0]
    tj.armature = 0.001
    _geom(knob, "oven_door_tab", BOX, (0.01, 0.02, 0.015), pos=(0, 0, 0.012), rgba=(0.75, 0.75, 0.78, 1),
          mass=0.01, friction=(1.5, 0.02, 0.0001))
    s = knob.add_site()
    s.name = "oven_door_tab"
    s.pos = [0, 0, 0.014]


def _add_toaster(spec: mujoco.MjSpec) -> None:
    toaster = spec.worldbody.add_body()
    toaster.name = "toaster"
    toaster.pos = [0.32, 0.50, 0.0]
    _geom(toaster, "toaster_body", BOX, (0.06, 0.09, 0.07), pos=(0, 0, 0.07), rgba=(0.75, 0.15, 0.12, 1))
    _visual(toaster, "toaster_slot", BOX, (0.012, 0.06, 0.001), pos=(0, 0, 0.1405), rgba=(0.05, 0.05, 0.05, 1))
    lever = toaster.add_body()
    lever.name = "toaster_lever"
    lever.pos = [-0.075, 0, 0.115]
    # Held up against gravity (a real lever's spring): without it the lever crept down through
    # its friction and "plunged" itself in 19 steps with no robot motion.
    lever.gravcomp = 1.0
    j = lever.add_joint()
    j.name = "toaster_plunger"
    j.type = mujoco.mjtJoint.mjJNT_SLIDE
    j.axis = [0, 0, -1]   # positive = pressed down
    j.range = [0, TOASTER_TRAVEL]
    j.damping = [5.0, 0.0, 0.0]
    j.frictionloss = 1.5  # the lever latches where it is pushed
    _geom(lever, "toaster_lever", BOX, (0.02, 0.022, 0.008), rgba=(0.1, 0.1, 0.1, 1), mass=0.05)
    s = lever.add_site()
    s.name = "toaster_lever"
    s.pos = [0, 0, 0.008]


def _free(spec: mujoco.MjSpec, name: str, index: int):
    body = spec.worldbody.add_body()
    body.name = name
    body.pos = (PARK_ORIGIN + [0, -1.2 + 0.13 * index, 0.05]).tolist()
    body.add_freejoint().name = f"{name}_free"
    return body


def _site(body, name, pos):
    s = body.add_site()
    s.name = name
    s.pos = list(pos)


def _container(body, name, half, wall, rgba, mass, handle=False):
    """An open box: floor + four walls (the jar and the mug)."""
    hx, hy, hz = half
    _geom(body, f"{name}_floor", BOX, (hx, hy, wall / 2), pos=(0, 0, wall / 2), rgba=rgba, mass=mass * 0.3)
    for k, (dx, dy) in enumerate(((1, 0), (-1, 0), (0, 1), (0, -1))):
        size = (wall / 2, hy, hz) if dx else (hx, wall / 2, hz)
        _geom(body, f"{name}_wall{k}", BOX, size, pos=(dx * (hx - wall / 2), dy * (hy - wall / 2), hz),
              rgba=rgba, mass=mass * 0.175)
    if handle:
        _geom(body, f"{name}_handle", BOX, (0.008, 0.012, hz * 0.6), pos=(0, -hy - 0.012, hz), rgba=rgba,
              mass=0.01)
    _site(body, f"{name}_center", (0, 0, 0))
    _site(body, f"{name}_rim", (0, 0, 2 * hz))


def _lid(body, name, half, plug, rgba):
    hx, hy, hz = half
    _geom(body, f"{name}_plate", BOX, (hx, hy, hz), pos=(0, 0, hz), rgba=rgba, mass=0.04)
    # A plug under the plate centres the lid on its container's opening.
    _geom(body, f"{name}_plug", CYL, (plug, 0.005), pos=(0, 0, -0.005), rgba=rgba, mass=0.01)
    # A tall knob: the fingertips reach 5 cm below the grasp point and must stay above the plate.
    _geom(body, f"{name}_knob", CYL, (0.012, 0.03), pos=(0, 0, 2 * hz + 0.03), rgba=(0.15, 0.15, 0.15, 1),
          mass=0.01, friction=(1.5, 0.02, 0.0001))
    _site(body, f"{name}_center", (0, 0, 0))
    _site(body, f"{name}_grasp", (0, 0, 2 * hz + FINGERTIP_DEPTH + 0.006))


GRIP_FRICTION = (1.5, 0.02, 0.0001)


def _bowl(b, name, rgba, inside_rgba):
    """A soup bowl with a lug handle: the gripper holds the lug, so the bowl can go deep into
    the oven while the hand stays outside it."""
    _geom(b, f"{name}_body", CYL, (0.04, 0.0225), pos=(0, 0, 0.0225), rgba=rgba, mass=0.08)
    _visual(b, f"{name}_inside", CYL, (0.033, 0.001), pos=(0, 0, 0.0455), rgba=inside_rgba)
    _geom(b, f"{name}_lug", BOX, (0.022, 0.012, 0.008), pos=(0.058, 0, 0.036), rgba=rgba,
          mass=0.01, friction=GRIP_FRICTION)
    _site(b, f"{name}_center", (0, 0, 0))
    _site(b, f"{name}_grasp", (0.068, 0, 0.058))


def _towel(b, name, rgba, fold_rgba):
    """A folded towel, tall enough to stick out below the fingertips when wiping."""
    _geom(b, f"{name}_body", BOX, (0.045, 0.019, 0.03), pos=(0, 0, 0.03), rgba=rgba, mass=0.05,
          friction=GRIP_FRICTION)
    _visual(b, f"{name}_fold", BOX, (0.0455, 0.0195, 0.002), pos=(0, 0, 0.04), rgba=fold_rgba)
    _site(b, f"{name}_center", (0, 0, 0))
    _site(b, f"{name}_grasp", (0, 0, 0.057))


def _add_objects(spec: mujoco.MjSpec) -> None:
    grip = GRIP_FRICTION
    i = iter(range(len(OBJECTS)))
    _bowl(_free(spec, "bowl", next(i)), "bowl", (0.85, 0.85, 0.9, 1), (0.55, 0.3, 0.15, 1))
    b = _free(spec, "plate", next(i))
    _geom(b, "plate_body", CYL, (0.07, 0.006), pos=(0, 0, 0.006), rgba=(0.95, 0.95, 0.95, 1), mass=0.1)
    _site(b, "plate_center", (0, 0, 0))
    b = _free(spec, "butter", next(i))
    butter = _geom(b, "butter_body", BOX, (0.03, 0.017, 0.013), pos=(0, 0, 0.013), rgba=(0.98, 0.88, 0.35, 1),
                   mass=0.05, friction=grip)
    # As hard as the fingertips (sim.robot): with the default softness the pinched butter crept
    # down the pads 1 cm per 5 s held, and a long carry in Baking Prep ended with it falling out.
    butter.solimp = list(FINGERTIP_SOLIMP)
    _site(b, "butter_center", (0, 0, 0))
    _site(b, "butter_grasp", (0, 0, 0.016))
    _towel(_free(spec, "towel", next(i)), "towel", (0.2, 0.45, 0.8, 1), (0.9, 0.9, 0.95, 1))
    b = _free(spec, "jar", next(i))
    _container(b, "jar", (0.06, 0.06, 0.035), 0.008, (0.55, 0.75, 0.70, 1), mass=0.4)
    b = _free(spec, "jar_lid", next(i))
    _lid(b, "jar_lid", (0.064, 0.064, 0.005), 0.048, (0.30, 0.55, 0.50, 1))
    b = _free(spec, "mug", next(i))
    _container(b, "mug", (0.045, 0.045, 0.04), 0.007, (0.85, 0.55, 0.25, 1), mass=0.3, handle=True)
    b = _free(spec, "mug_lid", next(i))
    _lid(b, "mug_lid", (0.049, 0.049, 0.005), 0.034, (0.65, 0.35, 0.15, 1))
    b = _free(spec, "teabag", next(i))
    # A teabag standing in the jar (a pouch tall enough for the finger pads to hold).
    _geom(b, "teabag_body", BOX, (0.016, 0.008, 0.02), pos=(0, 0, 0.02), rgba=(0.9, 0.85, 0.7, 1),
          mass=0.03, friction=grip)  # heavy enough not to be flicked out of the jar by a finger
    _visual(b, "teabag_tag", BOX, (0.006, 0.006, 0.001), pos=(0.016, 0, 0.041), rgba=(0.8, 0.1, 0.1, 1))
    _site(b, "teabag_center", (0, 0, 0))
    _site(b, "teabag_grasp", (0, 0, 0.03))
    b = _free(spec, "cup", next(i))
    _geom(b, "cup_body", CYL, (0.024, 0.04), pos=(0, 0, 0.04), rgba=(0.3, 0.7, 0.35, 1), mass=0.06,
          friction=grip)
    _site(b, "cup_center", (0, 0, 0))
    _site(b, "cup_grasp", (0, 0, 0.055))
    # L3 appearances: a banana and a watermelon slice where training had butter.
    b = _free(spec, "banana", next(i))
    # Two capsules at an angle: a curved banana that cannot roll away.
    for k, sgn in enumerate((1, -1)):
        quat = np.zeros(4)  # capsule axis along x (about y by 90 deg), then bent about z
        mujoco.mju_mulQuat(quat, [np.cos(sgn * 0.1), 0, 0, np.sin(sgn * 0.1)], [np.cos(np.pi / 4), 0, np.sin(np.pi / 4), 0])
        _geom(b, f"banana_body{k}", CAP, (0.016, 0.024), pos=(sgn * 0.024, 0.006, 0.016), quat=quat,
              rgba=(0.95, 0.85, 0.1, 1), mass=0.03, friction=grip)
    _visual(b, "banana_tip", SPH, (0.008,), pos=(0.052, 0.012, 0.016), rgba=(0.3, 0.25, 0.1, 1))
    _site(b, "banana_center", (0, 0, 0))
    _site(b, "banana_grasp", (0, 0, 0.018))
    b = _free(spec, "watermelon", next(i))
    _geom(b, "watermelon_body", BOX, (0.035, 0.017, 0.022), pos=(0, 0, 0.022), rgba=(0.9, 0.2, 0.25, 1),
          mass=0.06, friction=grip)
    _visual(b, "watermelon_rind", BOX, (0.035, 0.0175, 0.005), pos=(0, 0, 0.004), rgba=(0.1, 0.5, 0.15, 1))
    _site(b, "watermelon_center", (0, 0, 0))
    _site(b, "watermelon_grasp", (0, 0, 0.03))
    b = _free(spec, "toast", next(i))
    # A slice of toast standing on its edge, held by its rear end.
    _geom(b, "toast_body", BOX, (0.04, 0.011, 0.035), pos=(0, 0, 0.035), rgba=(0.80, 0.55, 0.25, 1),
          mass=0.04, friction=grip)
    _visual(b, "toast_crust", BOX, (0.041, 0.0115, 0.004), pos=(0, 0, 0.068), rgba=(0.55, 0.33, 0.12, 1))
    _site(b, "toast_center", (0, 0, 0))
    _site(b, "toast_grasp", (-0.026, 0, 0.048))  # held by its rear end
    # L3 appearances of training shapes (sim.scenes.L3_OBJECT_APPEARANCES says what they look like)
    _bowl(_free(spec, "pot", next(i)), "pot", (0.16, 0.40, 0.12, 1), (0.12, 0.30, 0.08, 1))
    _towel(_free(spec, "sponge", next(i)), "sponge", (0.95, 0.80, 0.20, 1), (0.10, 0.45, 0.15, 1))
    shapes = {
        "d_train_0": (CYL, (0.03, 0.045), (0.6, 0.6, 0.65, 1)),      # a tin
        "d_train_1": (BOX, (0.03, 0.04, 0.03), (0.4, 0.3, 0.6, 1)),  # a box
        "d_new_0": (SPH, (0.03,), (1.0, 0.5, 0.0, 1)),               # an orange
        "d_new_1": (CYL, (0.02, 0.06), (0.1, 0.1, 0.9, 1)),          # a bottle
        "d_new_2": (BOX, (0.05, 0.02, 0.02), (0.9, 0.1, 0.6, 1)),    # a pink brick
        "d_new_3": (CAP, (0.02, 0.03), (0.2, 0.9, 0.8, 1)),          # a cyan pill box
    }
    for name, (gtype, size, rgba) in shapes.items():
        b = _free(spec, name, next(i))
        z = size[-1] if gtype in (BOX, CYL) else size[0] + (size[1] if gtype == CAP else 0)
        _geom(b, f"{name}_body", gtype, size, pos=(0, 0, z), rgba=rgba, mass=0.1)
        _site(b, f"{name}_center", (0, 0, 0))


#: Camera name -> (position, look-at target, vertical field of view).
CAMERA_POSES = {
    "left": ((0.55, 0.95, 0.60), (0.50, 0.0, 0.05), 58),
    "right": ((0.55, -0.95, 0.60), (0.50, 0.0, 0.05), 58),
    "top": ((0.25, 0.0, 1.35), (0.55, 0.0, 0.0), 55),
}


def _add_cameras_and_lights(spec: mujoco.MjSpec) -> None:
    for name, (pos, target, fovy) in CAMERA_POSES.items():
        cam = spec.worldbody.add_camera()
        cam.name = name
        cam.pos = list(pos)
        cam.quat = _lookat_quat(pos, target)
        cam.fovy = fovy
    hand = spec.body("panda0_link7")
    cam = hand.add_camera()
    cam.name = "wrist"
    # On the hand, behind the fingers, looking along the gripper towards the fingertips.
    cam.pos = [0.07, 0.0, 0.09]
    cam.quat = _lookat_quat((0.07, 0, 0.09), (0.0, 0, 0.25), up=(1.0, 0.0, 0.0))
    cam.fovy = 75
    key = spec.worldbody.add_light()
    key.name = "key_light"
    key.pos = [0.4, 0.2, 2.0]
    key.dir = [0, 0, -1]
    key.diffuse = [0.7, 0.7, 0.7]
    key.castshadow = False
    fill = spec.worldbody.add_light()
    fill.name = "fill_light"
    fill.pos = [-0.5, -0.6, 1.5]
    fill.dir = [0.5, 0.4, -0.7]
    fill.diffuse = [0.3, 0.3, 0.3]
    fill.castshadow = False


def build_spec() -> mujoco.MjSpec:
    """The whole kitchen as an ``MjSpec`` (robot, fixtures, every object, cameras, lights)."""
    spec = panda_spec()
    spec.option.timestep = 0.002
    spec.option.noslip_iterations = 0
    spec.visual.quality.shadowsize = 0
    spec.visual.quality.offsamples = 0
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.3, 0.3, 0.3]
    spec.visual.map.znear = 0.01
    spec.visual.map.zfar = 5.0
    _materials(spec)
    _add_room(spec)
    _add_drawer(spec)
    _add_oven(spec)
    _add_toaster(spec)
    _add_objects(spec)
    _add_cameras_and_lights(spec)
    # Parts of one fixture never collide with each other: their joints keep them in place,
    # and the contacts would only cost time.
    for a, b in (("oven", "oven_door"), ("oven_door", "oven_door_tab"), ("oven", "oven_door_tab"),
                 ("toaster", "toaster_lever"), ("cabinet", "drawer")):
        ex = spec.add_exclude()
        ex.bodyname1, ex.bodyname2 = a, b
    return spec


_MODEL_CACHE: dict[str, mujoco.MjModel] = {}


def kitchen_model() -> mujoco.MjModel:
    """The compiled kitchen (compiled once per process; callers copy what they modify)."""
    if "kitchen" not in _MODEL_CACHE:
        _MODEL_CACHE["kitchen"] = build_spec().compile()
    return _MODEL_CACHE["kitchen"]
