"""The arm's IK: the pull towards the rest posture is capped per solve, so a converged solution
never slides across to another branch in one control step."""

import numpy as np
import pytest

from roboagent_study.sim.ik import ArmIK, top_down_quat
from roboagent_study.sim.levels import sample_episode
from roboagent_study.sim.robot import HOME_QPOS
from roboagent_study.sim.geometry import fingertips_clear
from roboagent_study.sim.tasks import get_task
from roboagent_study.sim.world import KitchenWorld


@pytest.fixture(scope="module")
def world():
    return KitchenWorld()


def _far_posture():
    q = np.asarray(HOME_QPOS, float).copy()
    q[[0, 2, 4, 6]] += [0.6, -0.7, 0.8, -0.9]   # far from rest along the self-motion directions
    return q


def test_the_rest_pull_moves_the_joints_at_most_null_step_per_solve(world):
    q0 = _far_posture()
    ik = ArmIK(world.model)
    pos, quat = ik.fk(q0)
    target = pos + np.array([0.004, -0.003, 0.002])   # a small task step: a few iterations
    solutions = {}
    for cap in (0.0, 0.05, np.inf):
        q, err = ik.solve(target, quat, q0, null_step=cap)
        assert err < 1e-3
        solutions[cap] = q
    pure = solutions[0.0]   # damped least squares alone: the least motion
    capped, uncapped = (np.linalg.norm(solutions[c] - pure) for c in (0.05, np.inf))
    assert capped <= 0.055
    assert uncapped > capped + 0.02   # uncapped, the pull drags it further


def test_null_step_must_not_be_negative(world):
    with pytest.raises(ValueError, match="null_step must be >= 0"):
        ArmIK(world.model, null_step=-0.1)


def test_a_path_of_small_steps_never_jumps_between_branches(world):
    ik = ArmIK(world.model)
    start = ik.fk(np.asarray(HOME_QPOS, float))[0]
    quat = top_down_quat(0.0, 0.6)   # the bowl grasp's pitch, moving level forwards and down
    q, err = ik.solve(start, quat, HOME_QPOS, iters=300)
    assert err < 1e-3
    for s in np.linspace(0, 1, 25)[1:]:
        target = start + s * np.array([0.25, -0.15, -0.15])
        q_new, err = ik.solve(target, quat, q)
        assert err < 0.01
        assert np.abs(q_new - q).max() < 0.5, f"joint jump {np.abs(q_new - q).max():.2f} rad at s={s:.2f}"
        q = q_new


@pytest.mark.parametrize("task", ["pick_bowl_table", "place_bowl_drawer"])
def test_the_bowl_is_set_where_the_hand_can_take_its_lug(world, task):
    for seed in range(12):
        sample_episode(world, get_task(task), "L1", np.random.default_rng(seed))
        if world.held("bowl"):
            continue
        assert fingertips_clear(world, "bowl"), f"seed {seed}: a fingertip would land on a fixture"


@pytest.mark.parametrize("task", ["slide_in_bowl", "slide_out_bowl", "pick_bowl_table"])
def test_expert_joint_targets_move_at_most_max_joint_step(world, task):
    from roboagent_study.experts import make_expert
    from roboagent_study.experts.base import MAX_JOINT_STEP

    for seed in range(3):
        rng = np.random.default_rng(seed)
        state = sample_episode(world, get_task(task), "L1", rng)
        expert = make_expert(get_task(task), world, rng, state)
        prev = world.data.ctrl[world.arm_act].copy()
        for _ in range(get_task(task).horizon):
            action = expert.act()
            assert np.abs(action[:7] - prev).max() <= MAX_JOINT_STEP + 1e-9
            prev = action[:7]
            world.set_ctrl(action[:7], action[7])
            world.step()
            if expert.done:
                break
