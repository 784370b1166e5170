"""Env speed against raw MuJoCo on the same scene: ``python -m roboagent_study.sim.benchmark``.

Raw = ``mj_step`` x 100 + four camera renders per control step, straight on the model, with the
same renderer; env = ``RoboPenKitchenEnv.step`` (action checks, clipping, task bookkeeping,
observation dict). Both replay the same expert actions, so physics and contacts match.
"""

from __future__ import annotations

import argparse
import json
import time

import mujoco
import numpy as np

from ..constants import CAMERAS
from .env import DEFAULT_IMAGE_HW, RoboPenKitchenEnv
from .world import SUBSTEPS


def _expert_actions(env: RoboPenKitchenEnv, seed: int) -> list[np.ndarray]:
    from ..experts import make_expert

    env.reset(seed=seed)
    expert = make_expert(env.task, env.world, np.random.default_rng(seed), env.state)
    return [expert.act() for _ in range(env.horizon)]


def benchmark(task: str = "pick_butter_drawer", image_size=DEFAULT_IMAGE_HW, steps: int = 200,
              seed: int = 0) -> dict:
    env = RoboPenKitchenEnv(task=task, level="L1", image_size=image_size)
    actions = _expert_actions(env, seed)
    # raw: the same model and data, stepped and rendered directly
    env.reset(seed=seed)
    m, d, renderer = env.world.model, env.world.data, env.renderer
    arm, fingers = env.world.arm_act, env.world.finger_act
    t0 = time.perf_counter()
    for i in range(steps):
        a = actions[i % len(actions)]
        d.ctrl[arm] = a[:7]
        d.ctrl[fingers] = 0.04 * (1 - a[7])
        mujoco.mj_step(m, d, nstep=SUBSTEPS)
        renderer.render(d)
    raw = steps / (time.perf_counter() - t0)
    env.reset(seed=seed)
    t0 = time.perf_counter()
    for i in range(steps):
        env.step(actions[i % len(actions)])
    wrapped = steps / (time.perf_counter() - t0)
    # where the time goes in raw stepping
    t0 = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(m, d, nstep=SUBSTEPS)
    physics_ms = (time.perf_counter() - t0) / steps * 1e3
    t0 = time.perf_counter()
    for _ in range(steps):
        renderer.render(d)
    render_ms = (time.perf_counter() - t0) / steps * 1e3
    env.close()
    return {"task": task, "image_size": list(image_size), "cameras": len(CAMERAS), "steps": steps,
            "raw_steps_per_s": raw, "env_steps_per_s": wrapped, "env_cost_ratio": raw / wrapped,
            "physics_ms_per_step": physics_ms, "render_ms_per_step": render_ms}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--task", default="pick_butter_drawer")
    p.add_argument("--image-size", nargs=2, type=int, default=list(DEFAULT_IMAGE_HW))
    p.add_argument("--steps", type=int, default=200)
    args = p.parse_args(argv)
    print(json.dumps(benchmark(args.task, tuple(args.image_size), args.steps), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
