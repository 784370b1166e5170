"""The task suite: 12 skills, 38 training tasks, 6 activities, and the held-out tasks.

A *task* is one skill on one object in a context ("Pick Butter"); an *activity* is a sequence
of tasks. Each task declares its initial-state sampler (``setup``), its success predicate
(computed from simulator state only) and its horizon in 5 Hz steps.

Start states of tasks that begin mid-activity are built so that they equal what the previous
task of the activity leaves behind: an object held in the gripper (``grasp_start``), a drawer
left open, a lid left on the table. Conversely the experts are closed-loop, so any task's end
state is a valid start for the next (``tests/sim/test_activities.py`` plays every activity).

Instruction sentences are those of the released MT-ACT task list where a task matches one.
Of the release's 38 entries, "Flap close" duplicates "Flap close oven door", "Place bowl on
the table" is replaced by the activity table's "Place bowl in the drawer" (Stow Bowl), and
"Cap lid on the mug with a bowl on the table" is left out to make room for the activity
table's Slide-In / Slide-Out Bowl and Pick Bowl (from the table), which the release lacks.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from .kitchen import DRAWER_HALF, DRAWER_TRAVEL, GRASPS, OVEN_DOOR_OPEN, OVEN_HALF, \
    WIPE_HALF
from .world import KitchenWorld

SKILLS = ("Slide-Open", "Slide-Close", "Flap-Open", "Flap-Close", "Cap", "Uncap", "Pick", "Place",
          "Wipe", "Plunge", "Slide-in", "Slide-out")
SPLITS = ("train", "L3", "L4", "plasticity")
LEVELS = ("train", "L1", "L2", "L3", "L4")
ACTIVITIES = {
    "heat_soup": ("flap_open_oven", "pick_bowl_table", "slide_in_bowl", "flap_close_oven"),
    "serve_soup": ("flap_open_oven", "pick_bowl_oven", "slide_out_bowl", "flap_close_oven"),
    "baking_prep": ("slide_open_drawer", "pick_butter_drawer", "place_butter_table", "slide_close_drawer"),
    "making_tea": ("uncap_jar", "place_lid_table", "pick_teabag_jar", "place_teabag_mug", "pick_lid_table",
                   "cap_jar"),
    "cleaning_up": ("pick_lid_table", "cap_jar", "slide_close_drawer", "flap_close_oven", "pick_towel_oven",
                    "wipe_counter_r2l"),
    "stow_bowl": ("slide_open_drawer", "pick_bowl_table", "place_bowl_drawer", "slide_close_drawer"),
}
ACTIVITY_TITLES = {"heat_soup": "Heat Soup", "serve_soup": "Serve Soup", "baking_prep": "Baking Prep",
                   "making_tea": "Making Tea", "cleaning_up": "Cleaning Up", "stow_bowl": "Stow Bowl"}

#: Minimum evaluation horizon (5 Hz steps) per skill, from the experts' longest demonstrations.
SKILL_HORIZON = {"Slide-Open": 45, "Slide-Close": 45, "Flap-Open": 65, "Flap-Close": 70, "Plunge": 40,
                 "Pick": 45, "Place": 55, "Wipe": 75, "Slide-in": 60, "Slide-out": 60, "Cap": 40, "Uncap": 40}

# Thresholds of the success predicates.
DRAWER_OPEN_Q = 0.12
DRAWER_CLOSED_Q = 0.015
DOOR_OPEN_ANGLE = 1.2
DOOR_CLOSED_ANGLE = 0.06
LEVER_PRESSED = 0.035
LIFT = 0.04


@dataclass(frozen=True)
class Task:
    """One task of the suite.

    name: identifier (snake case), also the RoboSet folder name in Title_Case.
    skill: one of ``SKILLS``.  obj: the object or fixture acted on.
    instruction: the language instruction the policy is conditioned on.
    activities: activities the task belongs to.  split: train / L3 / L4 / plasticity.
    horizon: steps (5 Hz) an evaluation rollout gets.
    setup: ``(world, rng, jitter) -> state`` places everything; ``jitter`` scales pose noise.
    success: ``(world, state) -> bool`` from simulator state.
    update: optional ``(world, state) -> None`` run after every step (e.g. wiped area).
    params: what the expert needs to know (direction, target region, ...).
    scene: a fixed scene name (the L4 kitchen) or None for the level's scene sampler.
    """

    name: str
    skill: str
    obj: str
    instruction: str
    activities: tuple[str, ...]
    split: str
    horizon: int
    setup: Callable
    success: Callable
    update: Callable | None = None
    params: dict = field(default_factory=dict)
    scene: str | None = None

    @property
    def folder_name(self) -> str:
        return "_".join(w.capitalize() for w in self.name.split("_"))


# --------------------------------------------------------------------------------------
# geometry helpers
def _u(rng, jitter, half):
    return float(rng.uniform(-half, half) * jitter)


def table_spot(world: KitchenWorld, rng, jitter, center=(0.42, 0.0), half=(0.04, 0.07)) -> np.ndarray:
    return np.array([center[0] + _u(rng, jitter, half[0]), center[1] + _u(rng, jitter, half[1]), 0.0])


#: Rough footprint radius of each object on the table (m), to keep placements apart.
FOOTPRINT = {"bowl": 0.06, "plate": 0.07, "butter": 0.035, "towel": 0.05, "jar": 0.08, "jar_lid": 0.075,
             "mug": 0.06, "mug_lid": 0.06, "teabag": 0.02, "cup": 0.025, "banana": 0.06, "watermelon": 0.04,
             "toast": 0.045}


def _in_fixture(world: KitchenWorld, x: float, y: float, r: float) -> bool:
    """Whether a disc of radius ``r`` at (x, y) overlaps a fixture (or the oven's open door)."""
    def box(cx, cy, hx, hy):
        return abs(x - cx) < hx + r and abs(y - cy) < hy + r
    cab = world.fixture_pos("cabinet")
    q = world.joint("drawer_slide")
    oven = world.fixture_pos("oven")
    toaster = world.fixture_pos("toaster")
    if box(cab[0] + 0.02, cab[1] + q / 2, DRAWER_HALF[0] + 0.03, DRAWER_HALF[1] + abs(q) / 2 + 0.01):
        return True
    # the oven is tall: keep the hand (10 cm either side of the fingers) clear of it too
    if box(oven[0], oven[1], OVEN_HALF[0] + 0.08, OVEN_HALF[1] + 0.08):
        return True
    door = world.joint("oven_door_hinge")
    if door > 0.2:
        reach = 2 * OVEN_HALF[2] * np.sin(door) + 0.09
        if box(oven[0] + OVEN_FRONT - reach / 2, oven[1], reach / 2, OVEN_HALF[1]):
            return True
    return box(toaster[0] - 0.01, toaster[1], 0.08, 0.1)


def free_table_spot(world: KitchenWorld, rng, obj: str, region=((0.30, 0.52), (-0.3, 0.3))) -> np.ndarray:
    """A random table spot where ``obj`` fits clear of every other placed object and fixture."""
    r = FOOTPRINT.get(obj, 0.05)
    xs = np.linspace(*region[0], 12)
    ys = np.linspace(*region[1], 31)
    cands = np.array([(x, y) for x in xs for y in ys])
    ok = np.ones(len(cands), bool)
    for other in world.placed:
        if other == obj or other.startswith("d_"):
            continue
        p = world.obj_pos(other)
        if p[2] > 0.2:   # not on the table
            continue
        ok &= np.linalg.norm(cands - p[:2], axis=1) > r + FOOTPRINT.get(other, 0.05) + 0.01
    for c in np.flatnonzero(ok):
        ok[c] = not _in_fixture(world, *cands[c], r)
    good = np.flatnonzero(ok)
    if len(good) == 0:
        raise RuntimeError(f"no free table spot for {obj}")
    x, y = cands[int(rng.choice(good))]
    return np.array([x, y, 0.0])


def oven_frame(world: KitchenWorld, p) -> np.ndarray:
    """World point -> oven frame (the oven is never rotated, only moved)."""
    return np.asarray(p, float) - world.fixture_pos("oven")


def oven_point(world: KitchenWorld, x, y=0.0, z=0.0) -> np.ndarray:
    return world.fixture_pos("oven") + np.array([x, y, z])


OVEN_FRONT = -OVEN_HALF[0]      # oven-frame x of the opening
OVEN_TRAY_Z = 0.044             # oven-frame z of the tray's top
OVEN_TOP_Z = 2 * OVEN_HALF[2]   # oven-frame z of its top surface
BOWL_IN_OVEN_X = -0.035         # oven-frame x of a bowl set inside (its lug stays inside the door)
TOAST_IN_OVEN_X = -0.085


def drawer_exposed_spot(world: KitchenWorld, q: float, rng, jitter) -> np.ndarray:
    """A point on the drawer bed that lies outside the cabinet when the drawer is at ``q``."""
    cab = world.fixture_pos("cabinet")
    side = np.sign(q) if q != 0 else 1.0
    y = cab[1] + q + side * (DRAWER_HALF[1] - 0.065) + _u(rng, jitter, 0.01)
    return np.array([cab[0] + 0.01 + _u(rng, jitter, 0.01), y, 0.018])


def container_rim(world: KitchenWorld, name: str) -> np.ndarray:
    return world.site_pos(f"{name}_rim")


def set_drawer(world, q):
    world.set_joint("drawer_slide", q)


def set_door(world, angle):
    world.set_joint("oven_door_hinge", angle)


def grasp_start(world: KitchenWorld, obj: str, rng, jitter, lift: float = 0.10) -> None:
    """Start with ``obj`` held, lifted ``lift`` above where it lies (the end of a Pick).

    The object must already be placed; the arm is put where the pick's expert leaves it.
    """
    from .ik import top_down_quat  # local: only setups that start in-hand need IK

    site, pitch, yaw_off = GRASPS[obj]
    world.forward()
    pos = world.obj_pos(obj) + np.array([0, 0, lift + _u(rng, jitter, 0.01)])
    world.place(obj, pos, world.obj_yaw(obj))
    world.forward()
    target = world.site_pos(site)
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


# --------------------------------------------------------------------------------------
# success predicates (simulator state only)
def drawer_opened(direction: int):
    def ok(world, state):
        q = world.joint("drawer_slide")
        if direction == 0:
            return abs(q) > DRAWER_OPEN_Q
        return direction * q > DRAWER_OPEN_Q
    return ok


def drawer_closed(world, state):
    return abs(world.joint("drawer_slide")) < DRAWER_CLOSED_Q


def door_opened(world, state):
    return world.joint("oven_door_hinge") > DOOR_OPEN_ANGLE


def door_closed(world, state):
    return world.joint("oven_door_hinge") < DOOR_CLOSED_ANGLE


def lever_pressed(world, state):
    return world.joint("toaster_plunger") > LEVER_PRESSED


def picked(obj: str, lift: float = LIFT):
    def ok(world, state):
        return world.held(obj) and world.obj_pos(obj)[2] > state["start_z"][obj] + lift
    return ok


def released(world, obj) -> bool:
    return not world.held(obj) and world.obj_speed(obj) < 0.05 and world.gripper_opening > 0.3


def on_table(obj: str):
    """Resting on the table top (touching it, whichever side down), outside every fixture, not held."""
    def ok(world, state):
        p = world.obj_pos(obj)
        if p[2] > 0.05 or not released(world, obj) or not world.touching_geom(obj, "table"):
            return False
        if in_drawer_xy(world, p) or inside_oven_xy(world, p):
            return False
        return 0.15 < p[0] < 0.85 and abs(p[1]) < 0.75
    return ok


def in_drawer_xy(world, p) -> bool:
    cab = world.fixture_pos("cabinet")
    rel = p[:2] - cab[:2] - np.array([0.0, world.joint("drawer_slide")])
    return abs(rel[0]) < DRAWER_HALF[0] and abs(rel[1]) < DRAWER_HALF[1]


def in_drawer(obj: str):
    def ok(world, state):
        p = world.obj_pos(obj)
        return in_drawer_xy(world, p) and 0.005 < p[2] < 0.05 and released(world, obj)
    return ok


def inside_oven_xy(world, p, margin=0.0) -> bool:
    o = oven_frame(world, p)
    return OVEN_FRONT + margin < o[0] < OVEN_HALF[0] and abs(o[1]) < OVEN_HALF[1] - 0.012


def in_oven(obj: str, points: tuple[str, ...]):
    """The object's reference points are all inside the cavity and it rests there."""
    def ok(world, state):
        if not released(world, obj):
            return False
        return all(inside_oven_xy(world, world.site_pos(s), margin=0.005) for s in points) and \
            oven_frame(world, world.obj_pos(obj))[2] < OVEN_TRAY_Z + 0.02
    return ok


def out_of_oven(obj: str, points: tuple[str, ...]):
    def ok(world, state):
        if not released(world, obj) or not world.touching_geom(obj, "table"):
            return False
        return all(oven_frame(world, world.site_pos(s))[0] < OVEN_FRONT - 0.01 for s in points)
    return ok


def lid_on(lid: str, container: str):
    def ok(world, state):
        rim = container_rim(world, container)
        p = world.obj_pos(lid)
        return (np.linalg.norm(p[:2] - rim[:2]) < 0.015 and abs(p[2] - rim[2]) < 0.008
                and released(world, lid))
    return ok


def lid_off(lid: str, container: str):
    def ok(world, state):
        rim = container_rim(world, container)
        return world.held(lid) and world.obj_pos(lid)[2] > rim[2] + 0.03
    return ok


def in_container(obj: str, container: str, inner_half: float):
    def ok(world, state):
        p, c = world.obj_pos(obj), world.obj_pos(container)
        rim = container_rim(world, container)
        return (np.all(np.abs(p[:2] - c[:2]) < inner_half) and p[2] < rim[2] and released(world, obj))
    return ok


WIPE_BINS = 12


def wipe_update(world: KitchenWorld, state: dict) -> None:
    """Marks the bins of the counter area the towel has passed over while touching it."""
    p = world.obj_pos("towel")
    area = world.site_pos("wipe_area")
    if p[2] > 0.006 or not world.held("towel") or abs(p[0] - area[0]) > WIPE_HALF[0] + 0.01:
        return
    edges = np.linspace(area[1] - WIPE_HALF[1], area[1] + WIPE_HALF[1], WIPE_BINS + 1)
    centers = 0.5 * (edges[1:] + edges[:-1])
    hit = np.abs(centers - p[1]) < 0.03
    wiped = state.setdefault("wiped_at", [None] * WIPE_BINS)
    step = state.get("step", 0)
    for i in np.flatnonzero(hit):
        if wiped[i] is None:
            wiped[i] = step


def wiped(direction: int):
    """At least 85% of the area wiped, in the instructed direction (+1 = towards +y, the left)."""
    def ok(world, state):
        times = state.get("wiped_at")
        if not times:
            return False
        done = [(i, t) for i, t in enumerate(times) if t is not None]
        if len(done) < 0.85 * WIPE_BINS:
            return False
        order = np.corrcoef([i for i, _ in done], [t for _, t in done])[0, 1] if len(done) > 2 else 0.0
        return bool(np.nan_to_num(order) * direction > 0.5)
    return ok


# --------------------------------------------------------------------------------------
# initial-state samplers (activity start states and their variations)
def record_start(world, state: dict) -> dict:
    """``state`` with the height every placed object starts at (what Pick measures lift from)."""
    world.forward()
    state["start_z"] = {o: float(world.obj_pos(o)[2]) for o in world.placed}
    return state


#: How far each open fingertip reaches across from a grasp point (m).
FINGER_REACH = 0.05


def fingertips_clear(world: KitchenWorld, obj: str) -> bool:
    """Whether both open fingertips, around ``obj``'s grasp point, clear every fixture."""
    site, _, yaw_off = GRASPS[obj]
    yaw = world.obj_yaw(obj) + yaw_off
    across = np.array([np.sin(yaw), -np.cos(yaw)])   # the fingers' closing axis
    grasp = world.site_pos(site)[:2]
    return not any(_in_fixture(world, *(grasp + k * FINGER_REACH * across), 0.01) for k in (-1, 1))


def _bowl_on_table(world, rng, jitter, center=(0.52, 0.0), tries: int = 20):
    # Lug roughly towards the robot, as a person sets a bowl down, where the fingers that take it
    # by the lug clear the fixtures (a lug turned towards the cabinet put a finger on its top).
    for _ in range(tries):
        world.place("bowl", table_spot(world, rng, jitter, center, (0.03, 0.04)), np.pi + _u(rng, jitter, 0.5))
        world.forward()
        if fingertips_clear(world, "bowl"):
            return


def _bowl_in_oven(world, rng, jitter):
    world.place("bowl", oven_point(world, BOWL_IN_OVEN_X + _u(rng, jitter, 0.005), _u(rng, jitter, 0.015), OVEN_TRAY_Z),
                np.pi + _u(rng, jitter, 0.15))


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
        q = q0
        if q == "open":
            q = float(rng.choice([-1, 1])) * (DRAWER_TRAVEL - 0.01 - abs(_u(rng, jitter, 0.02)))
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
    return np.array([cab[0] + 0.01, cab[1] + direction * (DRAWER_HALF[1] - 0.065 + _u(rng, jitter, 0.01)), 0.018])


def drawer_item_setup(obj: str, held: bool):
    """Drawer open with ``obj`` in its exposed part; if ``held``, the object starts lifted in hand."""
    def setup(world, rng, jitter):
        q = float(rng.choice([-1, 1])) * (DRAWER_TRAVEL - 0.01 - abs(_u(rng, jitter, 0.01)))
        set_drawer(world, q)
        world.forward()
        world.place(obj, drawer_exposed_spot(world, q, rng, jitter), np.pi / 2 + _u(rng, jitter, 0.2))
        state = record_start(world, {})
        if held:
            grasp_start(world, obj, rng, jitter)
        return state
    return setup


def oven_setup(angle: float | str, bowl: str | None = None, towel_on_top=False, bowl_on_top=False):
    def setup(world, rng, jitter):
        a = angle if angle != "open" else OVEN_DOOR_OPEN - abs(_u(rng, jitter, 0.1))
        set_door(world, a)
        if bowl == "table":
            _bowl_on_table(world, rng, jitter)
        elif bowl == "oven":
            _bowl_in_oven(world, rng, jitter)
        if towel_on_top:
            world.place("towel", oven_point(world, -0.07 + _u(rng, jitter, 0.015), _u(rng, jitter, 0.04), OVEN_TOP_Z),
                        np.pi / 2 + _u(rng, jitter, 0.3))
        if bowl_on_top:
            world.place("bowl", oven_point(world, 0.02 + _u(rng, jitter, 0.01), _u(rng, jitter, 0.03), OVEN_TOP_Z),
                        np.pi + _u(rng, jitter, 0.3))
        return record_start(world, {})
    return setup


def bowl_setup(where: str, held: bool, oven_open=True, drawer_open=False):
    def setup(world, rng, jitter):
        set_door(world, OVEN_DOOR_OPEN - abs(_u(rng, jitter, 0.1)) if oven_open else 0.0)
        if drawer_open:   # opened away from the bowl (towards the robot's left), as in Stow Bowl
            set_drawer(world, DRAWER_TRAVEL - 0.01)
        if where == "table":
            _bowl_on_table(world, rng, jitter)
        else:
            _bowl_in_oven(world, rng, jitter)
        state = record_start(world, {})
        if held:
            grasp_start(world, "bowl", rng, jitter, lift=0.10 if where == "table" else 0.015)
        return state
    return setup


#: Height of a lid's origin lying on the table (m).
LID_REST_Z = 0.009


def _jar_and_mug(world, rng, jitter, jar_lid_on=True, mug_lid_on=False, teabag="jar", lid_on_table=None,
                 mug=True):
    jar = table_spot(world, rng, jitter, (0.38, 0.12), (0.015, 0.015))
    world.place("jar", jar, _u(rng, jitter, 0.3))
    if mug:
        for _ in range(20):   # clear of the oven: the wrist reaching into the mug must not hit its door
            spot = table_spot(world, rng, jitter, (0.42, -0.15), (0.015, 0.015))
            if not _in_fixture(world, spot[0], spot[1], 0.06):
                break
        world.place("mug", spot, _u(rng, jitter, 0.3))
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
        world.place(lid_on_table, spot + np.array([0.0, 0.0, LID_REST_Z]), _u(rng, jitter, 0.5))
    if teabag == "jar":
        # (within 7 mm of the jar's centre: further out a finger lands on the jar's wall)
        world.place("teabag", jar + np.array([_u(rng, jitter, 0.007), _u(rng, jitter, 0.007), 0.009]),
                    _u(rng, jitter, 1.0))
    elif teabag == "mug":
        world.place("teabag", mug + np.array([0, 0, 0.008]), _u(rng, jitter, 1.0))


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
        set_door(world, OVEN_DOOR_OPEN - abs(_u(rng, jitter, 0.1)))
        world.place("towel", oven_point(world, -0.07 + _u(rng, jitter, 0.015), _u(rng, jitter, 0.04), OVEN_TOP_Z),
                    np.pi / 2 + _u(rng, jitter, 0.3))
        state = record_start(world, {})
        if held:
            grasp_start(world, held, rng, jitter, lift=0.10)
        return state
    return setup


def wipe_setup(direction: int):
    def setup(world, rng, jitter):
        world.place("towel", oven_point(world, -0.07 + _u(rng, jitter, 0.015), _u(rng, jitter, 0.04), OVEN_TOP_Z),
                    np.pi / 2 + _u(rng, jitter, 0.3))
        state = record_start(world, {"wiped_at": [None] * WIPE_BINS})
        grasp_start(world, "towel", rng, jitter)
        return state
    return setup


def toaster_setup(world, rng, jitter):
    world.set_joint("toaster_plunger", 0.0)
    return record_start(world, {})


def table_object_setup(obj: str, held=False, center=(0.42, 0.0), drawer_open=False, oven_open=False):
    def setup(world, rng, jitter):
        if drawer_open:   # opened away from the object on the table
            set_drawer(world, DRAWER_TRAVEL - 0.01)
        if oven_open:
            set_door(world, OVEN_DOOR_OPEN - abs(_u(rng, jitter, 0.1)))
        yaw = _u(rng, jitter, 0.6) + (0.0 if GRASPS.get(obj, (0, 0.0))[1] else float(rng.choice([0, np.pi / 2])))
        world.place(obj, table_spot(world, rng, jitter, center, (0.03, 0.05)), yaw)
        state = record_start(world, {})
        if held:
            grasp_start(world, obj, rng, jitter, lift=0.10)
        return state
    return setup


# --------------------------------------------------------------------------------------
# the registry
def _task(name, skill, obj, instruction, horizon, setup, success, activities=(), split="train", **kw):
    return Task(name, skill, obj, instruction, tuple(activities), split, horizon, setup, success, **kw)


_BOWL_POINTS = ("bowl_center", "bowl_grasp")


def _build_registry() -> dict[str, Task]:
    t = []
    # Drawer (released sentences 1-10). direction: -1 = towards the robot's right (-y).
    for d, side in ((-1, "l2r"), (1, "r2l")):
        words = "from left to right" if d == -1 else "from right to left"
        t.append(_task(f"slide_open_drawer_{side}", "Slide-Open", "drawer", f"Slide open drawer {words}", 25,
                       drawer_setup(0.0), drawer_opened(d), params={"direction": d}))
        t.append(_task(f"slide_close_drawer_{side}", "Slide-Close", "drawer", f"Slide close drawer {words}", 25,
                       drawer_setup(-d * (DRAWER_TRAVEL - 0.01)), drawer_closed, params={"direction": d}))
    t.append(_task("slide_open_drawer_l2r_bowl", "Slide-Open", "drawer",
                   "Slide open drawer from left to right with a bowl on the table", 25,
                   drawer_setup(0.0, ("bowl",)), drawer_opened(-1), params={"direction": -1}))
    t.append(_task("slide_open_drawer_r2l_plate", "Slide-Open", "drawer",
                   "Slide open drawer from right to left with a plate on the table", 25,
                   drawer_setup(0.0, ("plate",)), drawer_opened(1), params={"direction": 1}))
    t.append(_task("slide_close_drawer_l2r_plate", "Slide-Close", "drawer",
                   "Slide close drawer from left to right with a plate on the table", 25,
                   drawer_setup(DRAWER_TRAVEL - 0.01, ("plate",)), drawer_closed, params={"direction": -1}))
    t.append(_task("slide_close_drawer_r2l_bowl", "Slide-Close", "drawer",
                   "Slide close drawer from right to left with a bowl on the table", 25,
                   drawer_setup(-(DRAWER_TRAVEL - 0.01), ("bowl",)), drawer_closed, params={"direction": 1}))
    t.append(_task("slide_open_drawer", "Slide-Open", "drawer", "Slide open drawer", 25,
                   drawer_setup(0.0, butter=True), drawer_opened(0), ("baking_prep", "stow_bowl"),
                   params={"direction": 0}))
    t.append(_task("slide_close_drawer", "Slide-Close", "drawer", "Slide close drawer", 25,
                   drawer_setup("open"), drawer_closed, ("baking_prep", "cleaning_up", "stow_bowl"),
                   params={"direction": 0}))
    # Butter (11, 12)
    t.append(_task("pick_butter_drawer", "Pick", "butter", "Pick butter from the drawer", 25,
                   drawer_item_setup("butter", held=False), picked("butter"), ("baking_prep",)))
    t.append(_task("place_butter_table", "Place", "butter", "Place butter on the table", 25,
                   drawer_item_setup("butter", held=True), on_table("butter"), ("baking_prep",),
                   params={"target": "table"}))
    # Oven (13, 14, 32-35)
    t.append(_task("flap_open_oven", "Flap-Open", "oven", "Flap open oven door", 30,
                   oven_setup(0.0, bowl="table"), door_opened, ("heat_soup", "serve_soup")))
    t.append(_task("flap_close_oven", "Flap-Close", "oven", "Flap close oven door", 30,
                   oven_setup("open", bowl="oven"), door_closed, ("heat_soup", "serve_soup", "cleaning_up")))
    t.append(_task("flap_open_oven_towel", "Flap-Open", "oven", "Flap open oven door with a towel on it", 30,
                   oven_setup(0.0, towel_on_top=True), door_opened))
    t.append(_task("flap_close_oven_towel", "Flap-Close", "oven", "Flap close oven door with a towel on it", 30,
                   oven_setup("open", towel_on_top=True), door_closed))
    t.append(_task("flap_open_oven_bowl", "Flap-Open", "oven", "Flap open oven door with a bowl on it", 30,
                   oven_setup(0.0, bowl_on_top=True), door_opened))
    t.append(_task("flap_close_oven_bowl", "Flap-Close", "oven", "Flap close oven door with a bowl on it", 30,
                   oven_setup("open", bowl_on_top=True), door_closed))
    # Toaster (16)
    t.append(_task("plunge_toaster", "Plunge", "toaster", "Plunge toaster", 20, toaster_setup, lever_pressed))
    # Towel and wiping (17-19)
    t.append(_task("pick_towel_oven", "Pick", "towel", "Pick towel from the oven", 25,
                   oven_setup(0.0, towel_on_top=True), picked("towel"), ("cleaning_up",)))
    for d, side, words in ((1, "r2l", "from right to left"), (-1, "l2r", "from left to right")):
        t.append(_task(f"wipe_counter_{side}", "Wipe", "towel", f"Wipe counter {words}", 35,
                       wipe_setup(d), wiped(d), ("cleaning_up",) if side == "r2l" else (),
                       update=wipe_update, params={"direction": d}))
    # Bowl (20 and the activity table's bowl tasks)
    t.append(_task("pick_bowl_oven", "Pick", "bowl", "Pick bowl from the oven", 25,
                   bowl_setup("oven", held=False), picked("bowl", 0.01), ("serve_soup",)))
    t.append(_task("pick_bowl_table", "Pick", "bowl", "Pick bowl from the table", 25,
                   bowl_setup("table", held=False), picked("bowl"), ("heat_soup", "stow_bowl")))
    t.append(_task("slide_in_bowl", "Slide-in", "bowl", "Slide bowl into the oven", 35,
                   bowl_setup("table", held=True), in_oven("bowl", _BOWL_POINTS), ("heat_soup",)))
    t.append(_task("slide_out_bowl", "Slide-out", "bowl", "Slide bowl out of the oven", 35,
                   bowl_setup("oven", held=True), out_of_oven("bowl", _BOWL_POINTS), ("serve_soup",)))
    t.append(_task("place_bowl_drawer", "Place", "bowl", "Place bowl in the drawer", 30,
                   bowl_setup("table", held=True, oven_open=False, drawer_open=True), in_drawer("bowl"),
                   ("stow_bowl",), params={"target": "drawer"}))
    # Lids, jar, mug, tea (22-29, 36)
    t.append(_task("uncap_jar", "Uncap", "jar_lid", "Uncap lid from the jar", 25,
                   tea_setup(jar_lid_on=True), lid_off("jar_lid", "jar"), ("making_tea",),
                   params={"container": "jar"}))
    t.append(_task("uncap_mug", "Uncap", "mug_lid", "Uncap lid from the mug", 25,
                   tea_setup(jar_lid_on=False, mug_lid_on=True, teabag="none"), lid_off("mug_lid", "mug"),
                   params={"container": "mug"}))
    t.append(_task("cap_jar", "Cap", "jar_lid", "Cap lid on the jar", 30,
                   tea_setup(jar_lid_on=False, teabag="mug", lid_on_table="jar_lid", held="jar_lid"),
                   lid_on("jar_lid", "jar"), ("making_tea", "cleaning_up"), params={"container": "jar"}))
    t.append(_task("cap_mug", "Cap", "mug_lid", "Cap lid on the mug", 30,
                   tea_setup(jar_lid_on=False, teabag="mug", lid_on_table="mug_lid", held="mug_lid"),
                   lid_on("mug_lid", "mug"), params={"container": "mug"}))
    t.append(_task("cap_jar_bowl", "Cap", "jar_lid", "Cap lid on the jar with a bowl on the table", 30,
                   tea_setup(jar_lid_on=False, teabag="none", lid_on_table="jar_lid", held="jar_lid",
                             context=("bowl",)), lid_on("jar_lid", "jar"), params={"container": "jar"}))
    t.append(_task("place_lid_table", "Place", "jar_lid", "Place lid on the table", 30,
                   tea_setup(jar_lid_on=True, held="jar_lid"), on_table("jar_lid"), ("making_tea",),
                   params={"target": "table"}))
    t.append(_task("pick_lid_table", "Pick", "jar_lid", "Pick lid from the table", 25,
                   tea_setup(jar_lid_on=False, teabag="mug", lid_on_table="jar_lid"), picked("jar_lid"),
                   ("making_tea", "cleaning_up")))
    t.append(_task("pick_teabag_jar", "Pick", "teabag", "Pick teabag from the jar", 25,
                   tea_setup(jar_lid_on=False, lid_on_table="jar_lid"), picked("teabag", 0.06), ("making_tea",)))
    t.append(_task("place_teabag_mug", "Place", "teabag", "Place teabag in the mug", 30,
                   tea_setup(jar_lid_on=False, lid_on_table="jar_lid", held="teabag"),
                   in_container("teabag", "mug", 0.038), ("making_tea",), params={"target": "mug"}))
    # Cup (30, 31)
    t.append(_task("pick_cup_table", "Pick", "cup", "Pick cup from the table", 25,
                   table_object_setup("cup"), picked("cup")))
    t.append(_task("place_cup_drawer", "Place", "cup", "Place cup in the drawer", 30,
                   table_object_setup("cup", held=True, drawer_open=True), in_drawer("cup"),
                   params={"target": "drawer"}))
    # Held-out (L3): new object-skill combinations with objects of new appearance.
    for obj, word in (("banana", "banana"), ("watermelon", "watermelon slice")):
        t.append(_task(f"pick_{obj}_drawer", "Pick", obj, f"Pick {word} from the drawer", 25,
                       drawer_item_setup(obj, held=False), picked(obj), split="L3"))
        t.append(_task(f"place_{obj}_table", "Place", obj, f"Place {word} on the table", 25,
                       drawer_item_setup(obj, held=True), on_table(obj), split="L3", params={"target": "table"}))
    # L4: training tasks in a kitchen never seen.
    for base in ("flap_open_oven", "slide_open_drawer", "pick_butter_drawer"):
        b = next(x for x in t if x.name == base)
        t.append(Task(f"l4_{base}", b.skill, b.obj, b.instruction, (), "L4", b.horizon, b.setup, b.success,
                      b.update, dict(b.params), scene="kitchen_l4"))
    # Plasticity: the new task learned by fine-tuning.
    t.append(_task("place_toast_oven", "Place", "toast", "Place toast in the toaster oven", 35,
                   table_object_setup("toast", held=True, center=(0.50, 0.02), oven_open=True),
                   in_oven("toast", ("toast_center",)), split="plasticity", params={"target": "oven"}))
    # Activity membership comes from ACTIVITIES alone (one source of truth); every horizon leaves
    # a policy at least ~1.3x the expert's longest demonstration of the skill.
    t = [replace(x, activities=tuple(a for a, names in ACTIVITIES.items() if x.name in names),
                 horizon=max(x.horizon, SKILL_HORIZON[x.skill])) for x in t]
    reg = {x.name: x for x in t}
    if len(reg) != len(t):
        raise AssertionError("duplicate task names")
    return reg


TASKS: dict[str, Task] = _build_registry()

#: Activities whose start is not simply their first task's start state: Cleaning Up begins with
#: the kitchen left in use (drawer and oven open, a lid off its jar, the towel on the oven).
ACTIVITY_STARTS: dict[str, Callable] = {
    "cleaning_up": cleaning_setup(),
    # Stow Bowl: the drawer shut, the bowl on the table clear of the drawer's path.
    "stow_bowl": drawer_setup(0.0, ("bowl",), direction=1, bowl_at=(0.50, -0.03)),
    # Serve Soup: the soup is in the closed oven.
    "serve_soup": oven_setup(0.0, bowl="oven"),
}


def activity_start(activity: str) -> Callable:
    """The initial-state sampler of a whole-activity episode."""
    if activity not in ACTIVITIES:
        raise ValueError(f"unknown activity {activity!r}; valid: {sorted(ACTIVITIES)}")
    return ACTIVITY_STARTS.get(activity, TASKS[ACTIVITIES[activity][0]].setup)


def get_task(name: str) -> Task:
    if name not in TASKS:
        raise ValueError(f"unknown task {name!r}; valid tasks: {sorted(TASKS)}")
    return TASKS[name]


def tasks_in_split(split: str) -> list[str]:
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; valid: {SPLITS}")
    return [n for n, t in TASKS.items() if t.split == split]


TRAIN_TASKS = tuple(tasks_in_split("train"))
