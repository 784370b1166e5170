"""Start-state samplers: ``(world, rng, jitter) -> state`` lay out one task's start.

Start states of tasks that begin mid-activity equal what the previous task of the activity
leaves behind: an object held in the gripper (``grasp_start``), a drawer left open, a lid
left on the table. ``jitter`` scales every pose noise (the level's, ``sim.levels.jitter``).
"""

from __future__ import annotations

import numpy as np

from .geometry import (BOWL_IN_OVEN_X, FOOTPRINT, OVEN_TOP_Z, OVEN_TRAY_Z, container_rim, drawer_exposed_spot,
                       fingertips_clear, grasp_point, in_fixture, noise, oven_point, table_spot)
from .kitchen import DRAWER_HALF, DRAWER_TRAVEL, GRASPS, OVEN_DOOR_OPEN
from .success import WIPE_BINS
from .world import KitchenWorld


def set_drawer(world, q):
    world.set_joint("drawer_slide", q)


def set_door(world, angle):
    world.set_joint("oven_door_hinge", angle)


def record_start(world, state: dict) -> dict:
    """``state`` with the height every placed object starts at (what Pick measures lift from)."""
    world.forward()
    state["start_z"] = {o: float(world.obj_pos(o)[2]) for o in world.placed}
    return state


def grasp_start(world: KitchenWorld, obj: str, rng, jitter, lift: float = 0.10) -> None:
    """Start with ``obj`` held, lifted ``lift`` above where it lies (the end of a Pick).

    The object must already be placed; the arm is put where the pick's expert leaves it, the
    fingertips just above the object's base (held higher, a Place let it go from 3-4 cm up).
    """
    from .ik import top_down_quat  # local: only setups that start in-hand need IK

    _, pitch, yaw_off = GRASPS[obj]
    world.forward()
    pos = world.obj_pos(obj) + np.array([0, 0, lift + noise(rng, jitter, 0.01)])
    world.place(obj, pos, world.obj_yaw(obj))
    world.forward()
    target = grasp_point(world, obj)
    yaw = world.obj_yaw(obj) + yaw_off
    yaw = float(np.arctan2(np.sin(yaw), np.cos(yaw)))
    ik = world.ik
    q, err = ik.solve(target, top_down_quat(yaw, pitch), world.qp_arm, iters=200)
    if err > 0.01:
        raise RuntimeError(f"grasp_start: cannot reach {obj} at {np.round(target, 3)} (IK error {err:.3f} m)")
    world.reset_robot(q, gripper=1.0)
    # Fingers start at the object; the object floats until the fingers hold it.
    world.data.qpos[world.finger_qadr] = 0.03
    body = world.ids.body(obj)
    world.model.body_gravcomp[body] = 1.0
    world.step(150)
    world.model.body_gravcomp[body] = 0.0
    world.step(50)


def _bowl_on_table(world, rng, jitter, center=(0.52, 0.0), tries: int = 20, obj="bowl"):
    # Lug roughly towards the robot, as a person sets a bowl down, where the fingers that take it
    # by the lug clear the fixtures (a lug turned towards the cabinet put a finger on its top).
    for _ in range(tries):
        world.place(obj, table_spot(world, rng, jitter, center, (0.03, 0.04)), np.pi + noise(rng, jitter, 0.5))
        world.forward()
        if fingertips_clear(world, obj):
            return


def _bowl_in_oven(world, rng, jitter, obj="bowl"):
    world.place(obj, oven_point(world, BOWL_IN_OVEN_X + noise(rng, jitter, 0.005), noise(rng, jitter, 0.015), OVEN_TRAY_Z),
                np.pi + noise(rng, jitter, 0.15))


def _context(world, rng, jitter, *objs, bowl_at=(0.36, 0.02)):
    """Context objects the instruction mentions ("with a bowl on the table")."""
    for obj in objs:
        if obj == "bowl":
            _bowl_on_table(world, rng, jitter, center=bowl_at)
        elif obj == "plate":
            world.place("plate", table_spot(world, rng, jitter, (0.36, -0.02), (0.02, 0.04)))


def drawer_setup(q0: float | str, context=(), butter=False, direction=None, bowl_at=(0.36, 0.02)):
    """Drawer at ``q0`` ('open' = randomly open to either side), optional context objects.

    ``direction`` (the side a generic "open" goes, drawn when None) is kept in the state.
    """
    def setup(world, rng, jitter):
        if q0 == "open":
            q = float(rng.choice([-1, 1])) * (DRAWER_TRAVEL - 0.01 - abs(noise(rng, jitter, 0.02)))
        elif q0 == 0.0:   # shut, or left ajar by up to a centimetre
            q = noise(rng, jitter, 0.01)
        else:             # left open, not always all the way
            q = q0 - np.sign(q0) * abs(noise(rng, jitter, 0.02))
        set_drawer(world, q)
        state = {"direction": int(direction if direction is not None else rng.choice([-1, 1]))}
        if butter:
            # The butter lies at the end of the drawer that will be pulled out.
            world.place("butter", _drawer_item_spot(world, state["direction"], rng, jitter), np.pi / 2)
        _context(world, rng, jitter, *context, bowl_at=bowl_at)
        return record_start(world, state)
    return setup


def _drawer_item_spot(world, direction, rng, jitter):
    """Where an item lies in the closed drawer so that opening towards ``direction`` exposes it."""
    cab = world.fixture_pos("cabinet")
    return np.array([cab[0] + 0.01, cab[1] + direction * (DRAWER_HALF[1] - 0.065 + noise(rng, jitter, 0.01)), 0.018])


def drawer_item_setup(obj: str, held: bool):
    """Drawer open with ``obj`` in its exposed part; if ``held``, the object starts lifted in hand."""
    def setup(world, rng, jitter):
        q = float(rng.choice([-1, 1])) * (DRAWER_TRAVEL - 0.01 - abs(noise(rng, jitter, 0.01)))
        set_drawer(world, q)
        world.forward()
        world.place(obj, drawer_exposed_spot(world, q, rng, jitter), np.pi / 2 + noise(rng, jitter, 0.2))
        state = record_start(world, {})
        if held:
            grasp_start(world, obj, rng, jitter)
        return state
    return setup


def oven_setup(angle: float | str, bowl: str | None = None, towel_on_top=False, bowl_on_top=False):
    def setup(world, rng, jitter):
        a = angle if angle != "open" else OVEN_DOOR_OPEN - abs(noise(rng, jitter, 0.1))
        set_door(world, a)
        if bowl == "table":
            _bowl_on_table(world, rng, jitter)
        elif bowl == "oven":
            _bowl_in_oven(world, rng, jitter)
        if towel_on_top:
            world.place("towel", oven_point(world, -0.07 + noise(rng, jitter, 0.015), noise(rng, jitter, 0.04), OVEN_TOP_Z),
                        np.pi / 2 + noise(rng, jitter, 0.3))
        if bowl_on_top:
            world.place("bowl", oven_point(world, 0.02 + noise(rng, jitter, 0.01), noise(rng, jitter, 0.03), OVEN_TOP_Z),
                        np.pi + noise(rng, jitter, 0.3))
        return record_start(world, {})
    return setup


def bowl_setup(where: str, held: bool, oven_open=True, drawer_open=False, obj="bowl"):
    """A bowl-shaped ``obj`` on the table or in the oven (optionally in hand), the oven open."""
    def setup(world, rng, jitter):
        set_door(world, OVEN_DOOR_OPEN - abs(noise(rng, jitter, 0.1)) if oven_open else 0.0)
        if drawer_open:   # opened away from the bowl (towards the robot's left), as in Stow Bowl
            set_drawer(world, DRAWER_TRAVEL - 0.01)
        if where == "table":
            _bowl_on_table(world, rng, jitter, obj=obj)
        else:
            _bowl_in_oven(world, rng, jitter, obj=obj)
        state = record_start(world, {})
        if held:
            grasp_start(world, obj, rng, jitter, lift=0.10 if where == "table" else 0.015)
        return state
    return setup


#: Half width of the jar's lid (m; kitchen's jar_lid plate).
JAR_LID_HALF = 0.064
#: Height of a lid's origin lying on the table (m).
LID_REST_Z = 0.009


def _jar_and_mug(world, rng, jitter, jar_lid_on=True, mug_lid_on=False, teabag="jar", lid_on_table=None,
                 mug=True):
    jar = table_spot(world, rng, jitter, (0.38, 0.12), (0.015, 0.015))
    # its lid clear of the drawer's front: a lid touching it caught on it and slipped from the hand
    jar[0] = min(jar[0], world.fixture_pos("cabinet")[0] - DRAWER_HALF[0] - JAR_LID_HALF - 0.004)
    world.place("jar", jar, noise(rng, jitter, 0.3))
    if mug:
        for _ in range(20):   # clear of the oven: the wrist reaching into the mug must not hit its door
            spot = table_spot(world, rng, jitter, (0.42, -0.15), (0.015, 0.015))
            if not in_fixture(world, spot[0], spot[1], 0.06):
                break
        world.place("mug", spot, noise(rng, jitter, 0.3))
    world.forward()
    if jar_lid_on:
        world.place("jar_lid", container_rim(world, "jar") + np.array([0, 0, 0.001]), world.obj_yaw("jar"))
    if mug_lid_on:
        world.place("mug_lid", container_rim(world, "mug") + np.array([0, 0, 0.001]), world.obj_yaw("mug"))
    if lid_on_table:   # clear of the jar (an overlap pops the lid into the air) and at its resting height
        jar_xy = world.obj_pos("jar")[:2]
        for _ in range(20):
            spot = table_spot(world, rng, jitter, (0.30, -0.03), (0.01, 0.015))
            if np.linalg.norm(spot[:2] - jar_xy) > FOOTPRINT["jar"] + FOOTPRINT[lid_on_table]:
                break
        world.place(lid_on_table, spot + np.array([0.0, 0.0, LID_REST_Z]), noise(rng, jitter, 0.5))
    if teabag == "jar":
        # (within 7 mm of the jar's centre: further out a finger lands on the jar's wall)
        world.place("teabag", jar + np.array([noise(rng, jitter, 0.007), noise(rng, jitter, 0.007), 0.009]),
                    noise(rng, jitter, 1.0))
    elif teabag == "mug":
        world.place("teabag", mug + np.array([0, 0, 0.008]), noise(rng, jitter, 1.0))


def tea_setup(jar_lid_on=True, mug_lid_on=False, teabag="jar", lid_on_table=None, held=None, context=()):
    def setup(world, rng, jitter):
        _jar_and_mug(world, rng, jitter, jar_lid_on, mug_lid_on, teabag, lid_on_table)
        _context(world, rng, jitter, *context, bowl_at=(0.55, -0.02))
        state = record_start(world, {})
        if held:
            grasp_start(world, held, rng, jitter, lift=0.10)
        return state
    return setup


def cleaning_setup(held=None):
    """Cleaning Up: lid on the table by an open jar, drawer and oven left open, towel on the oven."""
    def setup(world, rng, jitter):
        # (the mug would stand where the open oven door lies: tea is over, it has been put away)
        _jar_and_mug(world, rng, jitter, jar_lid_on=False, teabag="none", lid_on_table="jar_lid", mug=False)
        # Left open towards the robot's left: opened the other way, its front would stand 1 cm
        # behind the jar, with no room for a hand to push the handle between them.
        set_drawer(world, DRAWER_TRAVEL - 0.01)
        set_door(world, OVEN_DOOR_OPEN - abs(noise(rng, jitter, 0.1)))
        world.place("towel", oven_point(world, -0.07 + noise(rng, jitter, 0.015), noise(rng, jitter, 0.04), OVEN_TOP_Z),
                    np.pi / 2 + noise(rng, jitter, 0.3))
        state = record_start(world, {})
        if held:
            grasp_start(world, held, rng, jitter, lift=0.10)
        return state
    return setup


def wipe_setup(direction: int, obj: str = "towel"):
    """The towel-shaped ``obj`` in hand, taken from the oven's top."""
    def setup(world, rng, jitter):
        world.place(obj, oven_point(world, -0.07 + noise(rng, jitter, 0.015), noise(rng, jitter, 0.04), OVEN_TOP_Z),
                    np.pi / 2 + noise(rng, jitter, 0.3))
        state = record_start(world, {"wiped_at": [None] * WIPE_BINS})
        grasp_start(world, obj, rng, jitter)
        return state
    return setup


def toaster_setup(world, rng, jitter):
    """The toaster somewhere along the counter's back edge: its lever is never where the hand starts."""
    world.shift_fixture("toaster", noise(rng, jitter, 0.03), noise(rng, jitter, 0.04))
    world.set_joint("toaster_plunger", 0.0)
    return record_start(world, {})


def table_object_setup(obj: str, held=False, center=(0.42, 0.0), drawer_open=False, oven_open=False):
    def setup(world, rng, jitter):
        if drawer_open:   # opened away from the object on the table
            set_drawer(world, DRAWER_TRAVEL - 0.01)
        if oven_open:
            set_door(world, OVEN_DOOR_OPEN - abs(noise(rng, jitter, 0.1)))
        yaw = noise(rng, jitter, 0.6) + (0.0 if GRASPS.get(obj, (0, 0.0))[1] else float(rng.choice([0, np.pi / 2])))
        world.place(obj, table_spot(world, rng, jitter, center, (0.03, 0.05)), yaw)
        state = record_start(world, {})
        if held:
            grasp_start(world, obj, rng, jitter, lift=0.10)
        return state
    return setup

