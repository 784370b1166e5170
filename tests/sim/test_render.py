"""The optimised renderer: its images match the unoptimised kitchen within the reported
difference, culling is exact, and it draws less."""

import mujoco
import numpy as np
import pytest

from roboagent_study.sim.benchmark import StockKitchen, benchmark
from roboagent_study.sim.env import RoboPenKitchenEnv
from roboagent_study.sim.render import MultiCamRenderer

#: Mean absolute pixel difference (0-255) allowed per camera against the stock renders; measured
#: 0.23 at most (the wrist camera, which sees the most curved surfaces up close).
MAX_MEAN_ABS_DIFF = 0.5


@pytest.fixture(scope="module")
def env():
    e = RoboPenKitchenEnv(task="pick_butter_drawer", level="L1")
    e.reset(seed=3)
    for _ in range(3):
        e.step(np.r_[e.world.qp_arm + 0.05, 1.0])
    yield e
    e.close()


def _diff(a, b):
    return float(np.abs(a.astype(np.int16) - b).mean())


def test_images_match_the_stock_renderer_within_the_reported_difference(env):
    stock = StockKitchen(env)
    stock.sync(env)
    ref = stock.render()
    ours = env.renderer.render(env.world.data)
    plain = MultiCamRenderer(env.world.model, *env.image_size, depth=False, optimized=False).render(env.world.data)
    stock.close()
    for cam in env.cameras:
        assert _diff(plain[cam][0], ref[cam]) == 0.0, cam  # unoptimised = stock MuJoCo
        d = _diff(ours[cam][0], ref[cam])
        assert d < MAX_MEAN_ABS_DIFF, (cam, d)
        # the structure is the same image: per-pixel differences are rare, not a shift
        assert (np.abs(ours[cam][0].astype(np.int16) - ref[cam]).max(axis=-1) > 8).mean() < 0.01, cam


def test_culling_changes_no_pixel(env):
    r = MultiCamRenderer(env.world.model, *env.image_size, depth=True)
    culled = r.render(env.world.data)
    assert all(r._culler.outside(env.world.data, v).any() for v in range(len(r.cameras)))
    r._culler = None  # every geom in every view
    full = r.render(env.world.data)
    for cam in r.cameras:
        np.testing.assert_array_equal(culled[cam][0], full[cam][0])
        np.testing.assert_array_equal(culled[cam][1], full[cam][1])
    r.close()


def test_the_optimised_scene_draws_no_sites_and_fewer_geoms(env):
    opt = MultiCamRenderer(env.world.model, *env.image_size, depth=False)
    plain = MultiCamRenderer(env.world.model, *env.image_size, depth=False, optimized=False)
    opt.render(env.world.data), plain.render(env.world.data)

    def kinds(r):
        return [r._scn.geoms[i].objtype for i in range(r._scn.ngeom)]

    assert mujoco.mjtObj.mjOBJ_SITE not in kinds(opt) and mujoco.mjtObj.mjOBJ_SITE in kinds(plain)
    assert opt._scn.ngeom < 0.75 * plain._scn.ngeom
    # the model's geom groups are restored after culling
    assert set(np.unique(env.world.model.geom_group)) == {0}
    opt.close(), plain.close()


def test_depth_is_read_only_when_wanted(env):
    frames = env.renderer.render(env.world.data)
    assert all(depth is None for _, depth in frames.values())


def test_benchmark_reports_both_rates_from_one_run():
    out = benchmark(image_size=(32, 56), rounds=1, steps=2, diff_steps=2)
    assert out["env_steps_per_s"] > 0 and out["stock_steps_per_s"] > 0
    assert out["ratio"] == pytest.approx(out["env_steps_per_s"] / out["stock_steps_per_s"])
    assert set(out["mean_abs_pixel_diff"]) == {"left", "right", "top", "wrist"}
    assert out["machine"]["cpu_model"] and isinstance(out["machine"]["cpu_flags"], list)
