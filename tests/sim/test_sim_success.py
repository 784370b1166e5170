"""Success that means done (issue 17, point 2): an object dropped or thrown onto its goal, or a
fixture flung past its threshold, does not count; one set down does."""

import numpy as np
import pytest

from roboagent_study.sim.geometry import container_rim, in_drawer_xy
from roboagent_study.sim.ik import top_down_quat
from roboagent_study.sim.levels import sample_episode
from roboagent_study.sim.tasks import get_task
from roboagent_study.sim.world import KitchenWorld


@pytest.fixture(scope="module")
def world():
    return KitchenWorld()


def _step(world, task, state, n=1):
    solved = False
    for _ in range(n):
        world.step()
        state["step"] = state.get("step", 0) + 1
        if task.update is not None:
            task.update(world, state)
        solved = solved or task.success(world, state)
    return solved


def _carry_over(world, task, state, obj, goal, height):
    """Move the held object's base to ``height`` above ``goal`` (hand level, as held)."""
    offset = world.obj_pos(obj) - world.ee_pos
    q, err = world.ik.solve(np.asarray(goal) + [0, 0, height] - offset, world.ee_quat, world.qp_arm, iters=200)
    assert err < 0.01
    solved = False
    q0 = world.qp_arm
    for s in np.linspace(0, 1, 12)[1:]:
        world.set_ctrl(q0 + s * (q - q0), 1.0)
        solved = _step(world, task, state) or solved
    solved = _step(world, task, state, 3) or solved
    assert world.held(obj), "the object slipped while carried"
    return solved


def _goal(world, name):
    if name == "place_butter_table":
        return np.array([0.40, -0.05, 0.0])
    if name == "place_cup_drawer":
        cab = world.fixture_pos("cabinet")
        return np.array([cab[0] + 0.01, cab[1] + world.joint("drawer_slide"), 0.018])
    return container_rim(world, "jar")   # cap_jar


def _landed(world, name, obj):
    """What the old predicates accepted: at the goal, out of the open hand, at rest."""
    p = world.obj_pos(obj)
    rest = not world.held(obj) and world.obj_speed(obj) < 0.05 and world.gripper_opening > 0.3
    if name == "place_butter_table":
        return rest and world.touching_geom(obj, "table")
    if name == "place_cup_drawer":
        return rest and in_drawer_xy(world, p) and 0.005 < p[2] < 0.05
    rim = container_rim(world, "jar")
    return rest and np.linalg.norm(p[:2] - rim[:2]) < 0.015 and abs(p[2] - rim[2]) < 0.008


CASES = [("place_butter_table", 0.15), ("place_cup_drawer", 0.12), ("cap_jar", 0.05)]


@pytest.mark.parametrize("name,height", CASES)
def test_an_object_dropped_onto_its_goal_is_not_placed(world, name, height):
    task = get_task(name)
    landed = 0
    for seed in range(3):
        state = sample_episode(world, task, "L1", np.random.default_rng(seed))
        assert not _carry_over(world, task, state, task.obj, _goal(world, name), height)
        world.set_ctrl(world.qp_arm, 0.0)   # open the hand
        assert not _step(world, task, state, 12), f"seed {seed}: a drop from {height} m counts as placed"
        landed += _landed(world, name, task.obj)
    assert landed, "no drop landed on the goal: the test shows nothing"


@pytest.mark.parametrize("name,height", [("place_butter_table", 0.06), ("cap_jar", 0.03)])
def test_an_object_thrown_onto_its_goal_is_not_placed(world, name, height):
    task = get_task(name)
    landed = 0
    for seed in range(3):
        state = sample_episode(world, task, "L1", np.random.default_rng(seed))
        goal = _goal(world, name)
        # let go 8 cm short of the goal, flung towards it
        assert not _carry_over(world, task, state, task.obj, goal + [-0.08, 0, 0], height)
        world.set_ctrl(world.qp_arm, 0.0)
        v = world._obj_dadr[task.obj]
        world.step(20)   # the fingers part
        world.data.qvel[v:v + 3] = [0.8, 0.0, 0.6]
        assert not _step(world, task, state, 12), f"seed {seed}: a throw counts as placed"
        landed += _landed(world, name, task.obj)
    if name == "place_butter_table":
        assert landed, "no throw landed on the goal: the test shows nothing"


def _withdraw(world, task, state, rise=0.08):
    """Raise the open hand straight up."""
    q, err = world.ik.solve(world.ee_pos + [0, 0, rise], world.ee_quat, world.qp_arm, iters=200)
    assert err < 0.01
    world.set_ctrl(q, 0.0)
    return _step(world, task, state, 5)


def test_an_object_set_down_is_placed(world):
    task = get_task("place_butter_table")
    state = sample_episode(world, task, "L1", np.random.default_rng(0))
    _carry_over(world, task, state, task.obj, _goal(world, task.name), 0.06)
    _carry_over(world, task, state, task.obj, _goal(world, task.name), 0.004)   # lowered onto it
    world.set_ctrl(world.qp_arm, 0.0)
    _step(world, task, state, 8)
    assert _withdraw(world, task, state)


@pytest.mark.parametrize("name,joint,value,speed", [
    ("slide_open_drawer_r2l", "drawer_slide", 0.13, 0.6),
    ("slide_close_drawer_l2r", "drawer_slide", 0.0, -0.6),
    ("flap_open_oven", "oven_door_hinge", 1.3, 2.0),
    ("flap_close_oven", "oven_door_hinge", 0.03, -2.0),
])
def test_a_fixture_swinging_past_its_threshold_is_not_done(world, name, joint, value, speed):
    task = get_task(name)
    state = sample_episode(world, task, "L1", np.random.default_rng(0))
    world.set_joint(joint, value)
    world.forward()
    assert task.success(world, state), "at rest there, the task is done"
    world.data.qvel[world.ids.joint_dof(joint)] = speed
    assert not task.success(world, state), "still moving, it is not"


# Chance does not place on the table: the audit's random stand-in set held objects down on the
# open table often enough to pass for a policy, so "on the table" asks for the work area in
# front of the robot and a hand that has withdrawn.

def _set_down(world, task, state, goal):
    """Carry the held object over ``goal``, lower it onto it and open the hand (no withdrawal)."""
    _carry_over(world, task, state, task.obj, goal, 0.06)
    _carry_over(world, task, state, task.obj, goal, 0.004)
    world.set_ctrl(world.qp_arm, 0.0)
    return _step(world, task, state, 8)


@pytest.mark.parametrize("name", ["place_butter_table", "place_lid_table"])
def test_a_place_is_done_only_once_the_hand_has_withdrawn(world, name):
    task = get_task(name)
    state = sample_episode(world, task, "L1", np.random.default_rng(0))
    assert not _set_down(world, task, state, np.array([0.40, -0.05, 0.0])), "placed with the hand still on it"
    assert _withdraw(world, task, state), "not placed after the hand rose off it"


def test_a_set_down_among_the_fixtures_is_not_on_the_table(world):
    # Where random walks set things down: at the back of the table between the fixtures (or
    # against the robot's base, which a top-down hand cannot reach to script it here).
    task = get_task("place_lid_table")
    state = sample_episode(world, task, "L1", np.random.default_rng(1))
    _set_down(world, task, state, np.array([0.61, -0.05, 0.0]))
    assert world.touching_geom(task.obj, "table") and not world.held(task.obj)
    assert not _withdraw(world, task, state)


def test_the_release_height_test_is_two_sided(world):
    """Let go within RELEASE_DROP above and RELEASE_RISE below where it rests: an object let go
    lower than it ends up (tossed up onto its goal) was not set down either (issue 29)."""
    from roboagent_study.sim.success import RELEASE_DROP, RELEASE_RISE, let_down

    task = get_task("place_butter_table")
    sample_episode(world, task, "L1", np.random.default_rng(0))
    world.reset_robot(world.qp_arm, gripper=0.0)
    world.place("butter", (0.40, -0.05, 0.0), 0.0)
    world.step(40)
    rest = world.obj_pos("butter")
    assert not world.touched_by_hand("butter") and world.obj_speed("butter") < 0.01

    def let_go_at(dz):
        return let_down(world, {"held_at": {"butter": (rest + [0, 0, dz]).tolist()}}, "butter")
    assert let_go_at(0.0) and let_go_at(RELEASE_DROP - 0.005) and let_go_at(-RELEASE_RISE + 0.005)
    assert not let_go_at(RELEASE_DROP + 0.005), "dropped from above"
    assert not let_go_at(-RELEASE_RISE - 0.005), "let go below where it rests: tossed up onto it"
