"""One plan per skill: end-effector waypoints, one comment per waypoint (as in ACT's scripts).

Every plan reads the world when it builds the next segment, so it works from any valid start
(a drawer opened to either side, a bowl wherever the previous task left it).
"""

from __future__ import annotations

from typing import Iterator

import numpy as np

from ..sim.geometry import (BOWL_IN_OVEN_X, OVEN_FRONT, OVEN_TOP_Z, OVEN_TRAY_Z, TOAST_IN_OVEN_X, container_rim,
                            drawer_exposed_spot, free_table_spot, grasp_point, inside_oven_xy, oven_frame, oven_point)
from ..sim.kitchen import FINGERTIP_DEPTH, GRASPS, OVEN_HALF, WIPE_HALF, shape
from ..sim.tasks import Task
from .base import ExpertContext, Grip, Hold, Move, Path

CLOSED, OPEN = 1.0, 0.0
#: The gripper command whose fingers part just wider than the teabag (3.4 cm): they fit inside the
#: jar and the mug, where a fully open hand touches the walls.
TEABAG_OPENING = 0.58
UP = np.array([0.0, 0.0, 1.0])


def wrap(a: float) -> float:
    return float(np.arctan2(np.sin(a), np.cos(a)))


def _ee_yaw(ctx: ExpertContext) -> float:
    """Heading of the gripper's x axis now."""
    m = ctx.world.data.site_xmat[ctx.world.ee_site].reshape(3, 3)
    return float(np.arctan2(m[1, 0], m[0, 0]))


def _axis(yaw: float, pitch: float) -> np.ndarray:
    """Direction the fingers point (site z) for a gripper at ``yaw``/``pitch``."""
    return np.cos(pitch) * -UP + np.sin(pitch) * np.array([np.cos(yaw), np.sin(yaw), 0.0])


def _jit(ctx, scale=1.0) -> np.ndarray:
    return ctx.rng.normal(0.0, ctx.style.offset * scale, 3) * np.array([1, 1, 0.3])


SAFE_Z = 0.22  # end-effector height at which a held object clears every fixture
#: Carry speed (m/s) of a bowl held by its lug. The finger pads overhang the lug's outer end
#: and squeeze it out of the grip: carried, the bowl creeps along the lug away from the hand
#: (2 cm over a carry to the oven at 0.18 m/s) until the pads slip off its end. Carried
#: slower it creeps less, and the IK's pull towards its rest posture has more steps to keep
#: the wrist off its limits (collect lost 3 of 23 Slide-in attempts at 0.18 m/s).
BOWL_CARRY_SPEED = 0.12


def transit(ctx: ExpertContext, target: np.ndarray, yaw: float, grip: float, pitch: float = 0.0,
            speed: float = 0.2) -> Iterator:
    """Rise to a safe height, travel over ``target``, descend onto it (a person's carry)."""
    now = ctx.world.ee_pos
    safe = max(SAFE_Z, float(target[2]))
    if np.linalg.norm((target - now)[:2]) > 0.05:
        if now[2] < safe - 0.02:
            yield Move(np.array([now[0], now[1], safe]), yaw, grip, speed, pitch)      # rise clear
        # joint-space tracking bows the path: travel a little above the target, then settle
        travel = max(safe, float(now[2]), float(target[2]) + 0.04)
        yield Move(np.array([target[0], target[1], travel]), yaw, grip, speed, pitch)  # travel over it
        yield Hold(1)
    yield Move(target, yaw, grip, speed, pitch)                                         # descend


def _lift_away(ctx, yaw, grip, dz=0.10, pitch=0.0):
    """Rise clear of whatever was just done."""
    return Move(ctx.world.ee_pos + UP * dz, yaw, grip, 0.2, pitch)


# --------------------------------------------------------------------------------------
def slide_drawer(ctx: ExpertContext, direction: int, close: bool) -> Iterator:
    """Push the drawer's handle sideways with the closed fingers."""
    w = ctx.world
    q = w.joint("drawer_slide")
    if close:
        direction = -int(np.sign(q)) or 1
        travel = -q + direction * 0.005   # a little past shut: the hand's give left it 3 mm open
    else:
        # "Slide open drawer" (no direction): the side the start state prepared, else either
        direction = direction or ctx.state.get("direction") or (1 if ctx.style.side > 0 else -1)
        travel = direction * 0.155 - q
    handle = w.site_pos("drawer_handle")
    yaw = 0.0  # the hand's wide side along y, so it passes in front of the cabinet's shelf
    # the side of the handle the push starts from, just off the drawer's front
    side = handle + np.array([-0.012, -direction * (0.022 + 0.026 + 0.012), 0.0]) + _jit(ctx)
    yield from transit(ctx, side + UP * ctx.style.approach, yaw, CLOSED, speed=0.25)  # above the start
    yield Move(side, yaw, CLOSED, 0.12)                                # down beside the handle
    end = side + np.array([0, travel + direction * 0.004, 0])
    yield Move(end, yaw, CLOSED, 0.12)                                 # push
    # off the handle before rising: the fingers still press on it (the hand lags its target), and
    # rising from there pushed a closed drawer 1.5 cm on past shut, open the other way (collect
    # lost 9 of 110 Slide-Close attempts so)
    yield Move(end - np.array([0, direction * 0.015, 0]), yaw, CLOSED, 0.1)   # back off the handle
    yield _lift_away(ctx, yaw, CLOSED, 0.08)                           # up and away


def flap_door(ctx: ExpertContext, open_: bool) -> Iterator:
    """Hold the door's handle and swing the door about its hinge.

    The handle's knob pivots on a post, so the hand keeps its orientation: the grasp point moves
    on the circle of the knob's pivot, shifted by the fixed pivot-to-grasp offset.
    """
    w = ctx.world
    yaw = 0.0  # fingers close along y, across the knob
    a1 = 1.38 if open_ else -0.03

    def geometry():
        hinge = w.data.xpos[w.ids.body("oven_door")].copy()
        pivot = w.data.xpos[w.ids.body("oven_door_tab")].copy()
        rel = pivot - hinge
        radius = float(np.hypot(rel[0], rel[2]))
        a0 = w.joint("oven_door_hinge")
        offset = w.site_pos("oven_door_tab") - pivot

        def on_arc(a):
            return hinge + np.array([-radius * np.sin(a), rel[1], radius * np.cos(a)]) + offset
        return a0, radius, on_arc

    a0, radius, on_arc = geometry()
    yield from transit(ctx, on_arc(a0) + UP * ctx.style.approach + _jit(ctx), yaw, OPEN, speed=0.25)  # above it
    a0, radius, on_arc = geometry()                                            # look again
    yield Move(on_arc(a0), yaw, OPEN, 0.1)                                     # fingers around the knob
    yield Grip(CLOSED, 2)                                                      # hold it
    a0, radius, on_arc = geometry()
    steps = int(np.ceil(abs(a1 - a0) * radius / (0.11 * 0.2)))
    yield Path(lambda s: on_arc(a0 + (a1 - a0) * (0.5 - 0.5 * np.cos(np.pi * s))), steps, yaw, CLOSED)  # swing
    yield Grip(OPEN, 2)                                                        # let go
    yield _lift_away(ctx, yaw, OPEN, 0.08)                                     # clear of the door


def plunge(ctx: ExpertContext) -> Iterator:
    w = ctx.world
    top = w.site_pos("toaster_lever")
    yaw = 0.0
    # on the lever's front half: its rear half lies 1.5 cm from the toaster's top edge, which a
    # fingertip catches on
    above = top + UP * FINGERTIP_DEPTH + np.array([-0.01, 0.0, 0.0]) + _jit(ctx)
    yield from transit(ctx, above + UP * ctx.style.approach, yaw, CLOSED, speed=0.25)  # above the lever
    yield Move(above + UP * 0.005, yaw, CLOSED, 0.1)                   # fingertips on it
    yield Move(above - UP * 0.052, yaw, CLOSED, 0.08)                  # press it down
    yield Hold(1)
    yield _lift_away(ctx, yaw, CLOSED, 0.1)                            # release upwards


# --------------------------------------------------------------------------------------
def grasp_pose(ctx: ExpertContext, obj: str) -> tuple[np.ndarray, float, float]:
    """Where the end-effector site goes to hold ``obj``: (position, yaw, pitch)."""
    w = ctx.world
    _, pitch, yaw_off = GRASPS[obj]
    yaw = w.obj_yaw(obj) + yaw_off
    if pitch == 0.0 and ctx.style.flip:   # symmetric grasp: either way round
        yaw += np.pi
    yaw = wrap(yaw)
    if pitch == 0.0:  # keep the wrist inside its range: prefer headings near the current one
        cur = _ee_yaw(ctx)
        if abs(wrap(yaw + np.pi - cur)) < abs(wrap(yaw - cur)) and not ctx.style.flip:
            yaw = wrap(yaw + np.pi)
    return grasp_point(w, obj), yaw, pitch


def pick(ctx: ExpertContext, obj: str, lift: float = 0.10, opening: float = OPEN,
         final_speed: float = 0.1) -> Iterator:
    pos, yaw, pitch = grasp_pose(ctx, obj)
    axis = _axis(yaw, pitch)
    approach = ctx.style.approach
    where = ctx.world.obj_pos(obj)
    if inside_oven_xy(ctx.world, where) and oven_frame(ctx.world, where)[2] < OVEN_TOP_Z - 0.03:
        # inside the oven the hand comes in level, under the oven's top, from well outside it
        axis = np.array([axis[0], axis[1], 0.0]) / max(1e-6, np.hypot(axis[0], axis[1]))
        approach = 0.12 + 0.3 * approach
    pre = pos - axis * approach + _jit(ctx)
    yield from transit(ctx, pre + UP * 0.03, yaw, opening, pitch, 0.25)  # above the object, open
    yield Move(pre, yaw, opening, 0.2, pitch)                 # pre-grasp, on the approach axis
    yield Move(pos, yaw, opening, final_speed, pitch)         # fingers around the grasp point
    yield Grip(CLOSED, 3)                                     # close
    yield Move(pos + UP * lift, yaw, CLOSED, 0.12, pitch)     # lift


def _held_offset(ctx: ExpertContext, obj: str) -> tuple[np.ndarray, float]:
    """The object's base relative to the end-effector, and its heading relative to the gripper's."""
    w = ctx.world
    return w.obj_pos(obj) - w.ee_pos, wrap(w.obj_yaw(obj) - _ee_yaw(ctx))


def _rot(v: np.ndarray, a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])


def carry_pose(ctx, obj, target_base, target_obj_yaw=None):
    """End-effector position/yaw that puts the held object's base at ``target_base``."""
    offset, rel_yaw = _held_offset(ctx, obj)
    yaw0 = _ee_yaw(ctx)
    yaw = yaw0 if target_obj_yaw is None else wrap(target_obj_yaw - rel_yaw)
    return np.asarray(target_base, float) - _rot(offset, yaw - yaw0), yaw


def place(ctx: ExpertContext, obj: str, target_base: np.ndarray, drop: float = 0.006,
          target_obj_yaw=None, approach_height: float = 0.06, release: float = OPEN) -> Iterator:
    """Carry the held object above ``target_base``, lower it, release, rise.

    release: how far the fingers open to let go (OPEN, or part way where they are inside a
    container: they open fully once they have risen out of it).
    """
    pitch = GRASPS[obj][1]
    above, yaw = carry_pose(ctx, obj, target_base + UP * approach_height, target_obj_yaw)
    down = above - UP * (approach_height - drop)
    # fingertips that reach below a flat object stop at the surface: release from there
    down[2] = max(down[2], target_base[2] + FINGERTIP_DEPTH * np.cos(pitch) + 0.004)
    above = above + _jit(ctx)
    # a bowl held by its lug swings and creeps out of the fingers: carry it gently
    yield from transit(ctx, above, yaw, CLOSED, pitch, speed=BOWL_CARRY_SPEED if shape(obj) == "bowl" else 0.2)  # over the target
    yield Move(down, yaw, CLOSED, 0.08, pitch)                # lower until it touches
    yield Grip(release, 2)                                    # release
    yield Move(down - _axis(yaw, pitch) * 0.06 + UP * 0.04, yaw, release, 0.15, pitch)  # back off
    if release != OPEN:
        yield Grip(OPEN, 2)                                   # open the hand, clear of everything


def place_on_table(ctx, obj) -> Iterator:
    w = ctx.world
    # a free spot on the table, clear of everything else standing there
    target = free_table_spot(w, ctx.rng, obj)
    yield from place(ctx, obj, target)


#: How far (rad) the bowl's lug may point off straight out of the drawer's tray.
BOWL_LUG_TOLERANCE = 0.3


def place_in_drawer(ctx, obj) -> Iterator:
    w = ctx.world
    spot = drawer_exposed_spot(w, w.joint("drawer_slide"), ctx.rng, 0.5)
    yaw = None
    if shape(obj) == "bowl":
        # The lug must point out of the tray (+x is the rear), within BOWL_LUG_TOLERANCE of
        # straight out: turning a bowl held at an angle all the way round while carrying it to
        # the far drawer pins the wrist at its limit and the arm swings onto another branch.
        off = wrap(w.obj_yaw(obj) - np.pi)
        yaw = np.pi + float(np.clip(off, -BOWL_LUG_TOLERANCE, BOWL_LUG_TOLERANCE))
    yield from place(ctx, obj, spot, target_obj_yaw=yaw, approach_height=0.08)


def place_in_mug(ctx, obj) -> Iterator:
    w = ctx.world
    rim = container_rim(w, "mug")
    # let go just inside the mug's opening, so the teabag cannot bounce out; the fingertips are
    # inside the mug then, and opened wide they wedged against its walls and lifted it out with
    # the rising hand (a third of collect's attempts): they part only as wide as to take the teabag
    target = np.array([*w.obj_pos("mug")[:2], rim[2] - 0.015])
    yield from place(ctx, obj, target, drop=0.0, approach_height=0.06, release=TEABAG_OPENING)


def cap(ctx: ExpertContext, lid: str, container: str) -> Iterator:
    w = ctx.world
    rim = container_rim(w, container)
    target = np.array([*w.obj_pos(container)[:2], rim[2]])
    yield from place(ctx, lid, target, drop=0.004, target_obj_yaw=w.obj_yaw(container), approach_height=0.05)


def slide_in(ctx: ExpertContext, obj: str = "bowl") -> Iterator:
    """Carry the object in through the oven's opening at tray height, set it down, back out."""
    w = ctx.world
    pitch = GRASPS[obj][1]
    bowl = shape(obj) == "bowl"
    obj_yaw = np.pi if bowl else 0.0     # the bowl's lug / the toast's end to the front
    depth = BOWL_IN_OVEN_X if bowl else TOAST_IN_OVEN_X
    inside = oven_point(w, depth, 0.0, OVEN_TRAY_Z + 0.004) + _jit(ctx) * np.array([0.5, 1, 0])
    front = oven_point(w, OVEN_FRONT - 0.12, inside[1] - w.fixture_pos("oven")[1], OVEN_TRAY_Z + 0.02)
    ee_front, yaw = carry_pose(ctx, obj, front + UP * 0.03, obj_yaw)
    carry = BOWL_CARRY_SPEED if bowl else 0.18
    yield from transit(ctx, ee_front, yaw, CLOSED, pitch, speed=carry)    # in front of the opening
    ee_in, _ = carry_pose(ctx, obj, inside + UP * 0.012, obj_yaw)
    yield Move(ee_in, yaw, CLOSED, 0.12, pitch)                           # slide it in
    yield Move(ee_in - UP * 0.012, yaw, CLOSED, 0.06, pitch)              # set it on the tray
    yield Grip(OPEN, 2)                                                   # release
    back = ee_in - UP * 0.012 + np.array([-0.14, 0, 0.0])
    yield Move(back, yaw, OPEN, 0.15, pitch)                              # back out of the oven
    yield Move(back + UP * 0.08, yaw, OPEN, 0.2, pitch)                   # clear


def slide_out(ctx: ExpertContext, obj: str = "bowl") -> Iterator:
    """Slide the held object out of the oven, over the door, and set it on the table beside it."""
    w = ctx.world
    pitch = GRASPS[obj][1]
    held_at = w.obj_pos(obj)
    out = held_at.copy()
    out[0] = w.fixture_pos("oven")[0] + OVEN_FRONT - 0.05
    out[2] = max(held_at[2], 0.09)                      # over the open door
    ee_out, yaw = carry_pose(ctx, obj, out, None)
    yield Move(ee_out, yaw, CLOSED, 0.12, pitch)                          # out through the opening
    side = 1.0 if w.fixture_pos("oven")[1] < 0 else -1.0                   # towards the table's middle
    spot = out.copy()
    spot[1] = w.fixture_pos("oven")[1] + side * (OVEN_HALF[1] + 0.07)
    spot[0] = w.fixture_pos("oven")[0] + OVEN_FRONT - 0.05   # beside the door, within easy reach
    spot[2] = 0.0
    yield from place(ctx, obj, spot, approach_height=0.06)


def wipe(ctx: ExpertContext, direction: int, obj: str = "towel") -> Iterator:
    w = ctx.world
    area = w.site_pos("wipe_area")
    start = area + np.array([0, -direction * (WIPE_HALF[1] - 0.005), 0.0]) + _jit(ctx) * np.array([1, 0, 0])
    end = area + np.array([0, direction * (WIPE_HALF[1] - 0.005), 0.0])
    ee_above, yaw = carry_pose(ctx, obj, start + UP * 0.05, None)
    offset = ee_above - (start + UP * 0.05)
    yield from transit(ctx, ee_above, yaw, CLOSED)                          # above the area's start
    yield Move(start + offset - UP * 0.004, yaw, CLOSED, 0.08)              # towel onto the counter
    yield Move(end + offset - UP * 0.004, yaw, CLOSED, 0.09, min_steps=8)    # wipe across
    yield Move(end + offset + UP * 0.06, yaw, CLOSED, 0.15)                 # lift


# --------------------------------------------------------------------------------------
def plan_for(task: Task):
    """The plan (a function of the expert context) that solves ``task``."""
    s, o, p = task.skill, task.obj, task.params
    if s in ("Slide-Open", "Slide-Close"):
        return lambda ctx: slide_drawer(ctx, p.get("direction", 0), close=s == "Slide-Close")
    if s in ("Flap-Open", "Flap-Close"):
        return lambda ctx: flap_door(ctx, open_=s == "Flap-Open")
    if s == "Plunge":
        return plunge
    if s == "Pick":
        if o == "teabag":
            # slowly into the jar: a fingertip that lags sideways lands on the small teabag
            return lambda ctx: pick(ctx, o, lift=0.12, opening=TEABAG_OPENING, final_speed=0.05)
        lift = 0.025 if task.name == "pick_bowl_oven" else 0.10   # under the oven top; clears 1 cm with sag
        return lambda ctx: pick(ctx, o, lift=lift)
    if s == "Uncap":
        return lambda ctx: pick(ctx, o, lift=0.10)
    if s == "Cap":
        return lambda ctx: cap(ctx, o, p["container"])
    if s == "Place":
        target = p.get("target")
        if target == "table":
            return lambda ctx: place_on_table(ctx, o)
        if target == "drawer":
            return lambda ctx: place_in_drawer(ctx, o)
        if target == "mug":
            return lambda ctx: place_in_mug(ctx, o)
        if target == "oven":
            return lambda ctx: slide_in(ctx, o)
    if s == "Slide-in":
        return lambda ctx: slide_in(ctx, o)
    if s == "Slide-out":
        return lambda ctx: slide_out(ctx, o)
    if s == "Wipe":
        return lambda ctx: wipe(ctx, p["direction"], o)
    raise ValueError(f"no expert plan for task {task.name!r} (skill {s!r}, params {p})")
