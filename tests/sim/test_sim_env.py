"""The Gymnasium env: API, determinism, bad input."""

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import roboagent_study  # noqa: F401  (registers the env)
from roboagent_study.sim.env import RoboPenKitchenEnv

SMALL = (32, 56)


@pytest.fixture(scope="module")
def env():
    e = RoboPenKitchenEnv(task="pick_butter_drawer", level="L1", image_size=SMALL)
    yield e
    e.close()


def test_make_registered_env():
    e = gymnasium.make("roboagent_study/RoboPenKitchen-v0", task="plunge_toaster", level="L2", image_size=SMALL)
    obs, info = e.reset(seed=3)
    assert set(obs) == {"rgb_left", "rgb_right", "rgb_top", "rgb_wrist", "qp_arm", "qp_ee"}
    assert obs["rgb_top"].shape == (32, 56, 3) and obs["rgb_top"].dtype == np.uint8
    assert obs["qp_arm"].shape == (7,) and obs["qp_ee"].shape == (1,)
    assert info["instruction"] == "Plunge toaster" and info["success"] is False
    e.close()


def test_check_env(env):
    check_env(env, skip_render_check=True)


def test_images_show_the_scene(env):
    obs, _ = env.reset(seed=0)
    for cam in ("left", "right", "top", "wrist"):
        img = obs[f"rgb_{cam}"]
        assert img.std() > 5, f"{cam} camera renders a flat image"


def test_reset_is_deterministic(env):
    a, _ = env.reset(seed=11)
    act = env.action_space.sample()
    a2 = env.step(act)[0]
    b, _ = env.reset(seed=11)
    b2 = env.step(act)[0]
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
        np.testing.assert_array_equal(a2[k], b2[k])
    c, _ = env.reset(seed=12)
    assert not np.array_equal(a["rgb_top"], c["rgb_top"])


def test_bad_actions_raise(env):
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(7))
    bad = np.zeros(8)
    bad[3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        env.step(bad)


def test_targets_beyond_limits_are_clipped(env):
    env.reset(seed=0)
    env.step(np.full(8, 100.0))
    assert np.all(env.world.data.ctrl[env.world.arm_act] <= env.world.arm_hi + 1e-9)
    assert np.all(env.world.data.ctrl[env.world.arm_act] >= env.world.arm_lo - 1e-9)


def test_unknown_task_and_level_list_valid_names():
    with pytest.raises(ValueError, match="valid tasks.*pick_butter_drawer"):
        RoboPenKitchenEnv(task="make_coffee")
    with pytest.raises(ValueError, match="valid levels"):
        RoboPenKitchenEnv(task="plunge_toaster", level="L9")
    with pytest.raises(ValueError, match="L4"):
        RoboPenKitchenEnv(task="plunge_toaster", level="L4")


def test_truncates_at_horizon():
    e = RoboPenKitchenEnv(task="plunge_toaster", level="L1", image_size=SMALL, horizon=3)
    obs, _ = e.reset(seed=0)
    hold = np.concatenate([obs["qp_arm"], [0.0]])
    flags = [e.step(hold)[3] for _ in range(3)]
    assert flags == [False, False, True]
    e.close()


def test_expert_solves_task_in_env():
    """An expert driving the env through ``step`` succeeds (the env adds nothing in between)."""
    from roboagent_study.experts import make_expert

    e = RoboPenKitchenEnv(task="slide_open_drawer_l2r", level="L1", image_size=SMALL)
    e.reset(seed=5)
    expert = make_expert(e.task, e.world, np.random.default_rng(5), e.state)
    done = False
    for _ in range(e.horizon):
        _, _, done, trunc, info = e.step(expert.act())
        if done or trunc:
            break
    assert done and info["success"]
    e.close()
