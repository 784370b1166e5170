"""Blocked views are black in what the policy receives; perturbations really move the scene."""

import numpy as np
import pytest
from conftest import fake_embeddings
from eval_testing import InProcessSource, RecordingPolicy

from roboagent_study.constants import CAMERAS, RGB_KEYS
from roboagent_study.evaluation.conditions import (blocked_views, mask_views, nudge_fixture, perturb,
                                                   perturbation_applied, push_object)
from roboagent_study.sim.kitchen import OVEN_DOOR_OPEN
from roboagent_study.evaluation.runner import evaluate
from roboagent_study.sim.env import RoboPenKitchenEnv
from roboagent_study.sim.tasks import get_task


def test_mask_views_zeros_only_the_chosen_views():
    obs = {RGB_KEYS[c]: np.full((4, 6, 3), 7, np.uint8) for c in CAMERAS}
    out = mask_views(obs, ("left", "wrist"))
    assert not out["rgb_left"].any() and not out["rgb_wrist"].any() and out["rgb_top"].all()
    assert out["rgb_left"].shape == (4, 6, 3) and out["rgb_left"].dtype == np.uint8
    assert obs["rgb_left"].all()  # the env's own observation is untouched
    rng = lambda: np.random.default_rng(5)  # noqa: E731
    assert blocked_views("blocked_2", rng()) == blocked_views("blocked_2", rng())
    assert [len(blocked_views(f"blocked_{k}", rng())) for k in (1, 2, 3)] == [1, 2, 3]
    assert blocked_views("none", rng()) == ()


def test_blocked_cameras_are_black_in_what_the_policy_receives(tmp_path, tiny_config):
    policy = RecordingPolicy()
    cfg = tiny_config(tasks=("plunge_toaster",), episodes=1, horizon=3, conditions=("none", "blocked_1", "blocked_3"))
    emb = fake_embeddings([get_task("plunge_toaster").instruction])
    res = evaluate(cfg, InProcessSource(policy), tmp_path, embeddings=emb)
    assert not res.errors and len(res.rows) == 3
    steps = [r["steps"] for r in res.rows]
    assert len(policy.seen) == sum(steps)
    start = 0
    for row, n in zip(res.rows, steps):
        blocked = set(filter(None, row["blocked_views"].split(";")))
        assert len(blocked) == {"none": 0, "blocked_1": 1, "blocked_3": 3}[row["condition"]]
        for obs in policy.seen[start:start + n]:
            for cam in CAMERAS:
                img = obs[RGB_KEYS[cam]]
                assert img.shape == (48, 84, 3)
                assert (not img.any()) if cam in blocked else img.any(), (row["condition"], cam)
            assert obs["lang"].shape == (384,)
        start += n


@pytest.fixture(scope="module")
def env():
    e = RoboPenKitchenEnv("pick_cup_table", "L1", image_size=(16, 24))
    yield e
    e.close()


def test_push_moves_a_free_object_a_few_cm_away_from_the_hand(env):
    for seed in range(4):
        env.reset(seed=10_000_001 + seed)
        before, hand = env.world.obj_pos("cup"), env.world.ee_pos
        what = push_object(env.world, "cup", np.random.default_rng(seed))
        after = env.world.obj_pos("cup")
        moved = np.linalg.norm((after - before)[:2])
        assert what.startswith("push cup") and 0.02 <= moved <= 0.04
        assert np.linalg.norm((after - hand)[:2]) > np.linalg.norm((before - hand)[:2])  # harder to reach


def test_fixture_nudge_stays_in_range_and_undoes_the_task(env):
    env.reset(seed=10_000_002, options={"task": "slide_close_drawer"})
    for q0 in (0.08, -0.08):   # half open, either side: pushed further open
        env.world.set_joint("drawer_slide", q0)
        what = nudge_fixture(env.world, get_task("slide_close_drawer"), "drawer", np.random.default_rng(1))
        q1 = env.world.joint("drawer_slide")
        assert what.startswith("nudge drawer_slide") and 0.02 <= abs(q1 - q0) <= 0.04 and abs(q1) > abs(q0)
    # Placing into an open drawer: pushed shut; a Slide-Open of a closed drawer: every move helps.
    env.world.set_joint("drawer_slide", 0.1)
    nudge_fixture(env.world, get_task("place_cup_drawer"), "drawer", np.random.default_rng(2))
    assert env.world.joint("drawer_slide") < 0.1
    env.world.set_joint("drawer_slide", 0.0)
    assert nudge_fixture(env.world, get_task("slide_open_drawer"), "drawer", np.random.default_rng(2)).startswith(
        "skipped")
    assert env.world.joint("drawer_slide") == 0.0


@pytest.mark.parametrize("seed", range(6))
def test_flap_open_at_its_limit_is_never_pushed_towards_the_goal(env, seed):
    """The old nudge reversed at a joint limit: flap-open starts shut (the limit), so it always
    opened the door for the policy. Away from the goal there is no room: skipped, not applied."""
    task = get_task("flap_open_oven")
    env.reset(seed=10_000_010 + seed, options={"task": task.name})
    q0 = env.world.joint("oven_door_hinge")
    what = perturb(env.world, task, np.random.default_rng(seed))
    assert env.world.joint("oven_door_hinge") <= q0 + 1e-9, what
    assert what.startswith("skipped") and not perturbation_applied(what)
    # Part-way open, the door is pushed shut, never further open.
    env.world.set_joint("oven_door_hinge", 0.6)
    env.world.forward()
    what = perturb(env.world, task, np.random.default_rng(seed))
    assert what.startswith("nudge oven_door") and 0.35 <= env.world.joint("oven_door_hinge") <= 0.5


def test_flap_close_is_pushed_open_not_shut(env):
    task = get_task("flap_close_oven")
    env.reset(seed=10_000_020, options={"task": task.name})
    env.world.set_joint("oven_door_hinge", OVEN_DOOR_OPEN - 0.5)
    env.world.forward()
    what = perturb(env.world, task, np.random.default_rng(3))
    assert what.startswith("nudge oven_door") and env.world.joint("oven_door_hinge") > OVEN_DOOR_OPEN - 0.5


def test_plunge_lever_is_lifted_not_pressed(env):
    task = get_task("plunge_toaster")
    env.reset(seed=10_000_030, options={"task": task.name})
    env.world.set_joint("toaster_plunger", 0.02)
    env.world.forward()
    assert perturb(env.world, task, np.random.default_rng(4)).startswith("nudge toaster_plunger")
    assert env.world.joint("toaster_plunger") < 0.02


def test_perturbation_applied_reads_the_row_text():
    assert perturbation_applied("push cup 3.1cm") and perturbation_applied("nudge oven_door_hinge -0.120")
    for text in ("", "skipped: object in hand, goal fixed", "not reached: ended at step 4", None):
        assert not perturbation_applied(text)


def test_perturbed_rows_say_what_happened(tmp_path, tiny_config):
    cfg = tiny_config(tasks=("pick_cup_table",), episodes=1, horizon=11, conditions=("perturbed",))
    res = evaluate(cfg, InProcessSource(RecordingPolicy()), tmp_path, embeddings=None)
    assert res.rows[0]["perturbation"].startswith("push cup")
