"""Env speed against stock MuJoCo on the same kitchen: ``python -m roboagent_study.sim.benchmark --json``.

* env: ``RoboPenKitchenEnv.step`` with its four cameras at the default size (physics, task
  bookkeeping, the optimised ``MultiCamRenderer``, the observation dict);
* stock: ``mj_step`` x 100 plus one stock ``mujoco.Renderer`` per camera (``update_scene`` +
  ``render``) on a copy of the same model, the kitchen as built, without render optimisation.

Both replay the same expert actions from the same state, in alternating rounds in one process
(machine load hits both alike); the figures are medians over the rounds. Also printed: the
mean absolute pixel difference (0-255 grey levels) between the env's images and the stock
renders of the same states, per camera.
"""

from __future__ import annotations

import argparse
import copy
import json
import statistics
import time

import mujoco
import numpy as np

from ..constants import CAMERAS, RGB_KEYS
from ..machine import machine_info
from .env import DEFAULT_IMAGE_HW, RoboPenKitchenEnv
from .world import SUBSTEPS


def _expert_actions(env: RoboPenKitchenEnv, seed: int) -> list[np.ndarray]:
    from ..experts import make_expert

    env.reset(seed=seed)
    expert = make_expert(env.task, env.world, np.random.default_rng(seed), env.state)
    return [expert.act() for _ in range(env.horizon)]


class StockKitchen:
    """``mj_step`` and one stock ``mujoco.Renderer`` per camera on a copy of ``env``'s model."""

    def __init__(self, env: RoboPenKitchenEnv):
        self.model = copy.deepcopy(env.world.model)
        self.data = mujoco.MjData(self.model)
        h, w = env.image_size
        self.renderers = {c: mujoco.Renderer(self.model, h, w) for c in env.cameras}
        self.arm, self.fingers = env.world.arm_act, env.world.finger_act

    def sync(self, env: RoboPenKitchenEnv) -> None:
        """Take ``env``'s simulation state (and scene: materials, lights, fixture placement)."""
        # what a scene changes (``KitchenWorld.apply_scene``), copied in place: the renderers hold the model
        for name in ("geom_matid", "geom_rgba", "body_pos", "body_quat", "light_pos", "light_diffuse"):
            getattr(self.model, name)[:] = getattr(env.world.model, name)
        mujoco.mj_copyData(self.data, self.model, env.world.data)

    def step(self, action: np.ndarray) -> dict[str, np.ndarray]:
        d = self.data
        d.ctrl[self.arm] = action[:7]
        d.ctrl[self.fingers] = 0.04 * (1 - action[7])
        mujoco.mj_step(self.model, d, nstep=SUBSTEPS)
        return self.render()

    def render(self) -> dict[str, np.ndarray]:
        out = {}
        for cam, r in self.renderers.items():
            r.update_scene(self.data, camera=cam)
            out[cam] = r.render()
        return out

    def close(self) -> None:
        for r in self.renderers.values():
            r.close()


def image_difference(env: RoboPenKitchenEnv, stock: StockKitchen, actions, steps: int) -> dict[str, float]:
    """Mean absolute pixel difference per camera, env images against stock renders of the same
    states (the stock kitchen follows the env's state step by step)."""
    diffs = {c: [] for c in env.cameras}
    for i in range(steps):
        obs = env.step(actions[i % len(actions)])[0]
        stock.sync(env)
        ref = stock.render()
        for c in env.cameras:
            diffs[c].append(np.abs(obs[RGB_KEYS[c]].astype(np.int16) - ref[c]).mean())
    return {c: float(np.mean(v)) for c, v in diffs.items()}


def benchmark(task: str = "pick_butter_drawer", image_size=DEFAULT_IMAGE_HW, rounds: int = 5,
              steps: int = 20, seed: int = 0, diff_steps: int = 20) -> dict:
    env = RoboPenKitchenEnv(task=task, level="L1", image_size=image_size)
    actions = _expert_actions(env, seed)
    env.reset(seed=seed)
    stock = StockKitchen(env)
    stock.sync(env)
    env.step(actions[0]), stock.step(actions[0])  # GL contexts and caches warm
    rates = {"env": [], "stock": []}
    i = 1
    for _ in range(rounds):
        t0 = time.perf_counter()
        for k in range(steps):
            env.step(actions[(i + k) % len(actions)])
        rates["env"].append(steps / (time.perf_counter() - t0))
        t0 = time.perf_counter()
        for k in range(steps):
            stock.step(actions[(i + k) % len(actions)])
        rates["stock"].append(steps / (time.perf_counter() - t0))
        i += steps
    env.reset(seed=seed)
    diff = image_difference(env, stock, actions, diff_steps)
    # where the env's time goes: physics alone and the optimised renders alone
    m, d = env.world.model, env.world.data
    t0 = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(m, d, nstep=SUBSTEPS)
    physics_ms = (time.perf_counter() - t0) / steps * 1e3
    t0 = time.perf_counter()
    for _ in range(steps):
        env.renderer.render(d)
    render_ms = (time.perf_counter() - t0) / steps * 1e3
    t0 = time.perf_counter()
    for _ in range(steps):
        stock.render()
    stock_render_ms = (time.perf_counter() - t0) / steps * 1e3
    stock.close()
    env.close()
    env_rate, stock_rate = statistics.median(rates["env"]), statistics.median(rates["stock"])
    return {"machine": machine_info(), "task": task, "image_size": list(image_size), "cameras": len(CAMERAS), "steps_per_round": steps,
            "rounds": rates, "env_steps_per_s": env_rate, "stock_steps_per_s": stock_rate,
            "ratio": env_rate / stock_rate, "physics_ms_per_step": physics_ms,
            "render_ms_per_step": render_ms, "stock_render_ms_per_step": stock_render_ms,
            "mean_abs_pixel_diff": diff}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="pick_butter_drawer")
    p.add_argument("--image-size", nargs=2, type=int, default=list(DEFAULT_IMAGE_HW))
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--steps", type=int, default=20, help="steps per round and side")
    p.add_argument("--json", action="store_true", help="print JSON only")
    args = p.parse_args(argv)
    out = benchmark(args.task, tuple(args.image_size), args.rounds, args.steps)
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"env {out['env_steps_per_s']:.1f} steps/s, stock {out['stock_steps_per_s']:.1f} steps/s "
              f"(x{out['ratio']:.2f}); render {out['render_ms_per_step']:.1f} ms vs stock "
              f"{out['stock_render_ms_per_step']:.1f} ms a step; pixel difference {out['mean_abs_pixel_diff']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
