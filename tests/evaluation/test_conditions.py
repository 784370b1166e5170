"""Blocked views are black in what the policy receives; perturbations really move the scene."""

import numpy as np
import pytest
from conftest import fake_embeddings
from eval_testing import InProcessSource, RecordingPolicy

from roboagent_study.constants import CAMERAS, RGB_KEYS
from roboagent_study.evaluation.conditions import blocked_views, mask_views, nudge_fixture, perturb, push_object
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


def test_push_moves_a_free_object_a_few_cm(env):
    env.reset(seed=10_000_001)
    before = env.world.obj_pos("cup")
    what = push_object(env.world, "cup", np.random.default_rng(0))
    moved = np.linalg.norm((env.world.obj_pos("cup") - before)[:2])
    assert what.startswith("push cup") and 0.02 <= moved <= 0.04


def test_fixture_nudge_stays_in_range(env):
    env.reset(seed=10_000_002, options={"task": "slide_open_drawer"})
    q0 = env.world.joint("drawer_slide")
    what = nudge_fixture(env.world, "drawer", np.random.default_rng(1))
    assert what.startswith("nudge drawer_slide") and 0.02 <= abs(env.world.joint("drawer_slide") - q0) <= 0.04
    assert perturb(env.world, get_task("flap_open_oven"), np.random.default_rng(2)).startswith("nudge oven_door")


def test_perturbed_rows_say_what_happened(tmp_path, tiny_config):
    cfg = tiny_config(tasks=("pick_cup_table",), episodes=1, horizon=11, conditions=("perturbed",))
    res = evaluate(cfg, InProcessSource(RecordingPolicy()), tmp_path, embeddings=None)
    assert res.rows[0]["perturbation"].startswith("push cup")
