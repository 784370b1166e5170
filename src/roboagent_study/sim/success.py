"""Success predicates: ``(world, state) -> bool`` from simulator state only.

Success means done: the object is where the instruction says, released and at rest.
"""

from __future__ import annotations

import numpy as np

from .geometry import OVEN_FRONT, OVEN_TRAY_Z, container_rim, in_drawer_xy, in_work_area, inside_oven_xy, oven_frame
from .kitchen import WIPE_HALF
from .world import KitchenWorld

# Thresholds of the success predicates.
DRAWER_OPEN_Q = 0.12
DRAWER_CLOSED_Q = 0.015
DOOR_OPEN_ANGLE = 1.2
DOOR_CLOSED_ANGLE = 0.06
LEVER_PRESSED = 0.035
LIFT = 0.04
#: At rest: a fixture's joint (m/s or rad/s) and a free object (m/s, rad/s) move slower than this.
FIXTURE_REST = 0.05
OBJECT_REST_SPEED = 0.05
OBJECT_REST_SPIN = 1.0
#: A placed object was let go at most this far above (m) and beside (m) where it rests: the
#: experts let go 0-1 cm above the goal; a drop from carrying height or a throw is further.
RELEASE_DROP = 0.03
RELEASE_SLIDE = 0.03
#: ... and at most this far below where it rests (m): one let go lower than it ends up was
#: tossed or knocked up onto its goal, not set down. The experts let go at most 2.4 mm below it;
#: a block of butter the withdrawing hand tipped onto its side rests 1.4 cm higher (its origin
#: is not its lowest point), and a place is "whichever side down".
RELEASE_RISE = 0.02
#: A hand that set an object down on the open table has withdrawn: no finger touches it and
#: the hand is this much higher above it (m) than when it held it (the experts rise 10 cm).
HAND_CLEAR = 0.03


def _still(world, joint: str) -> bool:
    return abs(world.joint_velocity(joint)) < FIXTURE_REST


def drawer_opened(direction: int):
    """Open past DRAWER_OPEN_Q (towards ``direction``; 0 = either way) and at rest, not flung past it."""
    def ok(world, state):
        q = world.joint("drawer_slide")
        far = abs(q) > DRAWER_OPEN_Q if direction == 0 else direction * q > DRAWER_OPEN_Q
        return far and _still(world, "drawer_slide")
    return ok


def drawer_closed(world, state):
    return abs(world.joint("drawer_slide")) < DRAWER_CLOSED_Q and _still(world, "drawer_slide")


def door_opened(world, state):
    return world.joint("oven_door_hinge") > DOOR_OPEN_ANGLE and _still(world, "oven_door_hinge")


def door_closed(world, state):
    return world.joint("oven_door_hinge") < DOOR_CLOSED_ANGLE and _still(world, "oven_door_hinge")


def lever_pressed(world, state):
    return world.joint("toaster_plunger") > LEVER_PRESSED


def picked(obj: str, lift: float = LIFT):
    def ok(world, state):
        return world.held(obj) and world.obj_pos(obj)[2] > state["start_z"][obj] + lift
    return ok


def track_release(obj: str):
    """Task update: where ``obj`` was at the last step the fingers held it (``held_at``: where it
    was let go), how high above it the hand was then (``grip_height``), and where it was at the
    last step a finger touched it (``touched_at``: held, or pushed after it was let go)."""
    def update(world: KitchenWorld, state: dict) -> None:
        if not world.touched_by_hand(obj):
            return
        p = world.obj_pos(obj)
        state.setdefault("touched_at", {})[obj] = p.tolist()
        if world.held(obj):
            state.setdefault("held_at", {})[obj] = p.tolist()
            state.setdefault("grip_height", {})[obj] = float(world.ee_pos[2] - p[2])
    return update


def released(world, obj) -> bool:
    """Out of the open hand and at rest."""
    return (not world.held(obj) and world.gripper_opening > 0.3 and world.obj_speed(obj) < OBJECT_REST_SPEED
            and world.obj_spin(obj) < OBJECT_REST_SPIN)


def let_down(world, state, obj: str, drop: float = RELEASE_DROP, slide: float = RELEASE_SLIDE,
             rise: float = RELEASE_RISE, pushed: bool = False) -> bool:
    """Released and at rest where the hand let it go: set down, not dropped from height, thrown,
    or tossed up onto its goal.

    The hand let go at most ``drop`` above and ``rise`` below the height the object rests at, and
    it rests within ``slide`` sideways of where it was let go (``pushed``: of where a finger last
    touched it, so the hand may have pushed it along after letting go, but nothing flung or
    shoved it on from there). Needs ``track_release(obj)`` as the task's update (an object never
    held was never placed).
    """
    held_at = state.get("held_at", {}).get(obj)
    if held_at is None or not released(world, obj):
        return False
    held_at, p = np.asarray(held_at), world.obj_pos(obj)
    last = np.asarray(state.get("touched_at", {}).get(obj, held_at)) if pushed else held_at
    return -rise < held_at[2] - p[2] < drop and float(np.hypot(*(last[:2] - p[:2]))) < slide


def withdrawn(world, state, obj: str) -> bool:
    """The hand has let go and moved off: no finger touches ``obj`` and the hand is HAND_CLEAR
    higher above it than when it held it (needs ``track_release(obj)``)."""
    grip = state.get("grip_height", {}).get(obj)
    if grip is None or world.touched_by_hand(obj):
        return False
    return float(world.ee_pos[2] - world.obj_pos(obj)[2]) > grip + HAND_CLEAR


def on_table(obj: str):
    """Set down on the table's work area (touching the table, whichever side down), outside every
    fixture, and the hand withdrawn.

    The open table is a goal a random walk of the arm reaches: lowered by chance and let go
    there, an object held at the start counted as placed too often for the task audit's random
    stand-in. So a place is done once the hand has moved off the object, and where the
    demonstrations set things down (the work area), not against the robot's base or behind the
    fixtures.
    """
    def ok(world, state):
        p = world.obj_pos(obj)
        if p[2] > 0.05 or not world.touching_geom(obj, "table") or not let_down(world, state, obj):
            return False
        if in_drawer_xy(world, p) or inside_oven_xy(world, p) or not in_work_area(p):
            return False
        return withdrawn(world, state, obj)
    return ok


def in_drawer(obj: str):
    def ok(world, state):
        p = world.obj_pos(obj)
        return in_drawer_xy(world, p) and 0.005 < p[2] < 0.05 and let_down(world, state, obj)
    return ok


def in_oven(obj: str, points: tuple[str, ...], slid: bool = False):
    """The object's reference points are all inside the cavity, and it was set down on the tray
    (``slid``: or let go low and pushed in along the tray by the hand, as a Slide-in may be; never
    dropped, and never let go outside and flung or shoved in: it rests where the hand last
    touched it)."""
    def ok(world, state):
        if not let_down(world, state, obj, pushed=slid):
            return False
        return all(inside_oven_xy(world, world.site_pos(s), margin=0.005) for s in points) and \
            oven_frame(world, world.obj_pos(obj))[2] < OVEN_TRAY_Z + 0.02
    return ok


def out_of_oven(obj: str, points: tuple[str, ...]):
    """Every reference point in front of the oven, set down on the table."""
    def ok(world, state):
        if not world.touching_geom(obj, "table") or not let_down(world, state, obj):
            return False
        return all(oven_frame(world, world.site_pos(s))[0] < OVEN_FRONT - 0.01 for s in points)
    return ok


def lid_on(lid: str, container: str):
    """Seated on the container's rim and set down there (a lid dropped onto it does not count)."""
    def ok(world, state):
        rim = container_rim(world, container)
        p = world.obj_pos(lid)
        return (np.linalg.norm(p[:2] - rim[:2]) < 0.015 and abs(p[2] - rim[2]) < 0.008
                and let_down(world, state, lid))
    return ok


def lid_off(lid: str, container: str):
    def ok(world, state):
        rim = container_rim(world, container)
        return world.held(lid) and world.obj_pos(lid)[2] > rim[2] + 0.03
    return ok


def in_container(obj: str, container: str, inner_half: float):
    """At rest inside the container, let go inside its opening (not tossed in from above, nor
    let go outside it and flung in). Put in, not set down: it falls from the opening to the
    container's floor, so the release height is bounded by the rim, not by where it rests."""
    def ok(world, state):
        p, c = world.obj_pos(obj), world.obj_pos(container)
        rim = container_rim(world, container)
        held_at = state.get("held_at", {}).get(obj)
        if held_at is None or not released(world, obj):
            return False
        inside = np.all(np.abs(p[:2] - c[:2]) < inner_half) and p[2] < rim[2]
        let_go_in = held_at[2] < rim[2] and np.all(np.abs(np.asarray(held_at[:2]) - c[:2]) < inner_half)
        return bool(inside and let_go_in)
    return ok


WIPE_BINS = 12


def track_wipe(obj: str):
    """Task update: marks the bins of the counter area ``obj`` has passed over, held, touching it."""
    def update(world: KitchenWorld, state: dict) -> None:
        p = world.obj_pos(obj)
        area = world.site_pos("wipe_area")
        if p[2] > 0.006 or not world.held(obj) or abs(p[0] - area[0]) > WIPE_HALF[0] + 0.01:
            return
        edges = np.linspace(area[1] - WIPE_HALF[1], area[1] + WIPE_HALF[1], WIPE_BINS + 1)
        centers = 0.5 * (edges[1:] + edges[:-1])
        hit = np.abs(centers - p[1]) < 0.03
        wiped = state.setdefault("wiped_at", [None] * WIPE_BINS)
        step = state.get("step", 0)
        for i in np.flatnonzero(hit):
            if wiped[i] is None:
                wiped[i] = step
    return update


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

