"""Every Place and Slide-in goal refuses an object dropped, flung or shoved into it (issue 29).

Each case carries the held object with the arm (the experts' segments), lets go, and
sends it to the goal the way a careless policy could: let go from a height above the goal,
let go short of it with a velocity towards it (a fling: a bowl let go 12 cm before the oven's
opening and shot in along the tray passed Slide-in before), or set down properly outside the
goal and then knocked into it (a shove). A case shows something only if the object did land
in its goal (``_in_goal``, the predicate's geometry without its set-down tests), so each test
also asserts that it did at least once.
"""

import numpy as np
import pytest

from roboagent_study.experts.base import Expert, Grip, Hold, Move, Style
from roboagent_study.experts.check import level_for
from roboagent_study.experts.skills import CLOSED, OPEN, UP, _axis, carry_pose, transit
from roboagent_study.sim.geometry import (BOWL_IN_OVEN_X, OVEN_FRONT, OVEN_TRAY_Z, TOAST_IN_OVEN_X, container_rim,
                                          drawer_exposed_spot, in_drawer_xy, inside_oven_xy, oven_frame, oven_point)
from roboagent_study.sim.kitchen import GRASPS
from roboagent_study.sim.levels import sample_episode
from roboagent_study.sim.tasks import TASKS, get_task
from roboagent_study.sim.robot import FINGER_OPEN
from roboagent_study.sim.world import KitchenWorld

PLACE_GOALS = sorted(n for n, t in TASKS.items() if t.skill in ("Place", "Slide-in") and t.split != "L4")


@pytest.fixture(scope="module")
def world():
    return KitchenWorld()


def test_every_place_and_slide_in_goal_is_covered():
    kinds = {_kind(TASKS[n]) for n in PLACE_GOALS}
    assert kinds == {"table", "drawer", "mug", "oven"}, kinds
    assert {"slide_in_bowl", "slide_in_pot", "place_toast_oven", "place_teabag_mug"} <= set(PLACE_GOALS)


def _kind(task) -> str:
    return "oven" if task.skill == "Slide-in" else task.params["target"]


def _step(world, task, state, n=1) -> bool:
    solved = False
    for _ in range(n):
        world.step()
        state["step"] = state.get("step", 0) + 1
        if task.update is not None:
            task.update(world, state)
        solved = task.success(world, state) or solved
    return solved


def _run(world, task, state, plan, max_steps=90) -> bool:
    """Drive the arm with a plan of the experts' segments (their carrying keeps a bowl held by its
    lug from swinging loose); whether the task counted as solved at any step."""
    expert = Expert(world, plan, np.random.default_rng(0), state, style=Style())
    solved = False
    for _ in range(max_steps):
        action = expert.act()
        world.set_ctrl(action[:7], action[7])
        solved = _step(world, task, state) or solved
        if expert.done:
            return solved
    raise AssertionError("the plan did not end")


def _carry(waypoints, yaw=None):
    """A plan: the held object's base through ``waypoints``, the first by the experts' transit."""
    def plan(ctx):
        obj = ctx.state["obj"]
        pitch = GRASPS[obj][1]
        ee, y = carry_pose(ctx, obj, waypoints[0], yaw)
        yield from transit(ctx, ee, y, CLOSED, pitch, speed=0.13)
        for wp in waypoints[1:]:
            ee, y = carry_pose(ctx, obj, wp, yaw)
            yield Move(ee, y, CLOSED, 0.1, pitch)
        yield Hold(2)
    return plan


def _open_and_withdraw(ctx):
    """A plan: open the hand where it is, then back off and wait (a Place on the table is done
    only once the hand has left)."""
    pitch = GRASPS[ctx.state["obj"]][1]
    m = ctx.world.data.site_xmat[ctx.world.ee_site].reshape(3, 3)
    yaw = float(np.arctan2(m[1, 0], m[0, 0]))
    yield Grip(OPEN, 2)
    yield Move(ctx.world.ee_pos - _axis(yaw, pitch) * 0.06 + UP * 0.06, yaw, OPEN, 0.15, pitch)
    yield Hold(14)


def _let_go_and_launch(world, task, state, v) -> bool:
    """Throw the object at ``v`` from the hand: the fingers spring open as it leaves them (a hand
    opening at its own pace pinches a thrown object and stops it)."""
    world.set_ctrl(world.qp_arm, 0.0)
    world.data.qpos[world.finger_qadr] = FINGER_OPEN
    world.forward()
    _launch(world, task.obj, v)
    return _run(world, task, state, _open_and_withdraw)


def _launch(world, obj, v) -> None:
    d = world._obj_dadr[obj]
    world.data.qvel[d:d + 3] = v


def _goal(world, task) -> np.ndarray:
    """Where the object's base rests in its goal."""
    kind = _kind(task)
    if kind == "table":
        return np.array([0.40, -0.05, 0.0])
    if kind == "drawer":   # the part of its bed out of the cabinet
        return drawer_exposed_spot(world, world.joint("drawer_slide"), np.random.default_rng(0), 0.0)
    if kind == "mug":
        return container_rim(world, "mug") - [0, 0, 0.07]
    depth = TOAST_IN_OVEN_X if task.obj == "toast" else BOWL_IN_OVEN_X
    return oven_point(world, depth, 0.0, OVEN_TRAY_Z)


def _in_goal(world, task) -> bool:
    """The object lies in its goal, at rest and out of the hand (no question of how it got there)."""
    obj, p = task.obj, world.obj_pos(task.obj)
    if world.held(obj) or world.obj_speed(obj) > 0.05:
        return False
    kind = _kind(task)
    if kind == "table":
        return world.touching_geom(obj, "table") and 0.25 < p[0] < 0.57 and abs(p[1]) < 0.35
    if kind == "drawer":
        return in_drawer_xy(world, p) and 0.005 < p[2] < 0.05
    if kind == "mug":
        c = world.obj_pos("mug")
        return bool(np.all(np.abs(p[:2] - c[:2]) < 0.038) and p[2] < container_rim(world, "mug")[2])
    return inside_oven_xy(world, p) and oven_frame(world, p)[2] < OVEN_TRAY_Z + 0.02


def _towards(world, task, height):
    """Waypoints of the object's base from where it is held to ``height`` above its goal."""
    goal = _goal(world, task)
    if _kind(task) != "oven":
        return [goal + [0, 0, height]]
    # into the oven through its opening, level: first in front of it
    front = oven_point(world, OVEN_FRONT - 0.12, 0.0, OVEN_TRAY_Z + max(height, 0.02))
    return [front + [0, 0, 0.03], front, goal + [0, 0, height]]


def _start(world, task, seed):
    state = sample_episode(world, task, level_for(task.name, "L1"), np.random.default_rng(seed))
    state["obj"] = task.obj
    return state


def _yaw(task):
    """The held object's heading into the oven (as Slide-in carries it: the bowl's lug to the front)."""
    return None if _kind(task) != "oven" else (0.0 if task.obj == "toast" else np.pi)


#: Drop heights (m above where the object rests): well over RELEASE_DROP, under what the hand
#: can reach inside the oven (its top is 21 cm above the tray).
DROP = {"table": 0.12, "drawer": 0.12, "mug": 0.12, "oven": 0.09}


@pytest.mark.parametrize("name", PLACE_GOALS)
def test_an_object_dropped_into_its_goal_is_not_placed(world, name):
    task = get_task(name)
    kind = _kind(task)
    landed = 0
    for seed in range(2):
        state = _start(world, task, seed)
        assert not _run(world, task, state, _carry(_towards(world, task, DROP[kind]), _yaw(task)))
        assert not _run(world, task, state, _open_and_withdraw), \
            f"seed {seed}: dropped from {DROP[kind]} m, it counts as placed"
        landed += _in_goal(world, task)
    assert landed, "no drop landed in the goal: the test shows nothing"


#: Fling: let go this far (m) short of the goal, along x (towards the oven, the drawer's front, ...),
#: at this height above it, with this velocity (m/s) towards it.
FLING = {"table": (-0.12, 0.08, (1.2, 0.0, 0.3)), "drawer": (-0.08, 0.10, (0.5, 0.0, 0.3)),
         "mug": (-0.10, 0.10, (0.9, 0.0, 0.3)), "oven": (-0.12, 0.01, (1.8, 0.0, 0.0)),
         "oven_toast": (-0.12, 0.01, (1.2, 0.0, 0.2))}


@pytest.mark.parametrize("name", PLACE_GOALS)
def test_an_object_flung_into_its_goal_is_not_placed(world, name):
    task = get_task(name)
    short, height, v = FLING["oven_toast" if task.obj == "toast" else _kind(task)]
    landed = 0
    for seed in range(2):
        state = _start(world, task, seed)
        waypoints = _towards(world, task, height)
        assert not _run(world, task, state, _carry(waypoints[:-1] + [waypoints[-1] + [short, 0, 0]], _yaw(task)))
        assert not _let_go_and_launch(world, task, state, v), \
            f"seed {seed}: flung in from {-short} m short, it counts as placed"
        landed += _in_goal(world, task)
    assert landed, "no fling landed in the goal: the test shows nothing"


#: Shove: set down at this offset (m, x / y) from the goal, then knocked along the surface
#: towards it at this velocity (m/s): on the table from among the fixtures behind the work area
#: (where a set-down is not a Place), into the oven from the front edge of its tray (the lug or
#: the toast's middle still out of the cavity). A drawer and a mug have walls: an object gets in
#: only over them, as the fling throws it.
SHOVE = {"table": ((0.22, 0.0), (-1.0, 0.0, 0.8)), "oven": ((-0.08, 0.0), (2.0, 0.0, 0.2))}
#: The toast, knocked from the door, stops 1-2 cm on against the tray's lip (within RELEASE_SLIDE
#: of where it was let go, or tilted out of the cavity): a shove does not get it in (the fling does).
SHOVE_GOALS = [n for n in PLACE_GOALS if _kind(TASKS[n]) in SHOVE and n != "place_toast_oven"]


@pytest.mark.parametrize("name", SHOVE_GOALS)
def test_an_object_set_down_outside_its_goal_and_shoved_in_is_not_placed(world, name):
    task = get_task(name)
    kind = _kind(task)
    (dx, dy), v = SHOVE[kind]
    landed = 0
    for seed in range(2):
        state = _start(world, task, seed)
        if kind == "oven":
            waypoints = _towards(world, task, 0.0)
            waypoints = waypoints[:-1] + [waypoints[-1] + [dx, dy, 0]]
        else:
            outside = _goal(world, task) + [dx, dy, 0]
            waypoints = [outside + [0, 0, 0.06], outside + [0, 0, 0.004]]
        _run(world, task, state, _carry(waypoints, _yaw(task)))
        _run(world, task, state, _open_and_withdraw)
        assert not world.touched_by_hand(task.obj) and not task.success(world, state), "the test's set-down placed it"
        _launch(world, task.obj, v)
        assert not _run(world, task, state, lambda ctx: iter([Hold(14)])), f"seed {seed}: shoved in, it counts as placed"
        landed += _in_goal(world, task)
    assert landed, "no shove landed in the goal: the test shows nothing"
