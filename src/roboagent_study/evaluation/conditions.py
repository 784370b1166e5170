"""Robustness conditions (paper, "Robustness analysis"): blocked cameras and active perturbations.

``blocked_k``  k of the four camera views are black (zeros) in what the policy receives for the
               whole episode; which views is drawn per episode from the condition seed. The env
               and the videos' raw frames are untouched: this is a failure of the cameras, not of
               the scene.
``perturbed``  once, at a step drawn from ``PERTURB_STEPS``, the scene is disturbed as a person
               would do by hand, always *away from the task's goal* (a perturbation that helps
               measures nothing):
               * the task's object, when it lies free, is pushed 2-4 cm away from the hand
                 (within 60 degrees of the hand-to-object direction): the policy must reach again;
               * an object already in the hand is left alone; its goal is moved instead when
                 the goal is an object (the mug a teabag goes into, the jar a lid goes on),
                 again away from the hand that carries the object;
               * a fixture (drawer, oven door, toaster lever) -- the task's object or its goal
                 -- has its joint nudged (drawer 2-4 cm, door 0.1-0.25 rad, lever 0.5-1 cm)
                 in the direction that undoes the task (``away_sign``): an opening task's door
                 is pushed shut, a closing task's pushed open, a place-in-drawer task's drawer
                 pushed shut. At a joint limit there is no such direction: skipped.
               A push that would make the object interpenetrate something is retried in other
               directions and skipped if none is free. Each episode row says what was done; a
               perturbation that was skipped (``skipped: ...``) or never reached (the episode
               ended first) was not applied (``perturbation_applied``), and such episodes are
               left out of the perturbed condition's success rate (``metrics``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..constants import CAMERAS, RGB_KEYS
from ..sim.kitchen import DRAWER_TRAVEL, OBJECTS, OVEN_DOOR_OPEN, TOASTER_TRAVEL
from ..sim.tasks import Task
from ..sim.world import KitchenWorld

#: Steps (0-based, before the action of that step is applied) at which a perturbation may happen.
PERTURB_STEPS = (5, 10)
#: Push distance of a free object (metres).
PUSH_RANGE = (0.02, 0.04)
#: Largest angle (radians) between a push and the hand-to-object heading.
PUSH_CONE = np.pi / 3
#: How a row's ``perturbation`` text begins when the scene was not disturbed.
NOT_APPLIED = ("skipped", "not reached")
#: Deepest interpenetration (metres) a push may create; resting contacts are shallower.
MAX_PENETRATION = 0.003
#: Fixture joints and their nudge range (in joint units) and limits.
FIXTURE_JOINTS = {
    "drawer": ("drawer_slide", (0.02, 0.04), (-(DRAWER_TRAVEL - 0.005), DRAWER_TRAVEL - 0.005)),
    "oven": ("oven_door_hinge", (0.10, 0.25), (0.0, OVEN_DOOR_OPEN)),
    "toaster": ("toaster_plunger", (0.005, 0.010), (0.0, TOASTER_TRAVEL)),
}
#: Place / cap targets that are fixtures (the table is not: nothing to disturb there).
_TARGET_FIXTURE = {"drawer": "drawer", "oven": "oven"}


def n_blocked(condition: str) -> int:
    return int(condition.split("_")[1]) if condition.startswith("blocked_") else 0


def blocked_views(condition: str, rng: np.random.Generator, cameras=CAMERAS) -> tuple[str, ...]:
    """The cameras blacked out under ``condition`` (empty unless ``blocked_k``), in camera order."""
    k = n_blocked(condition)
    if k == 0:
        return ()
    chosen = set(rng.choice(len(cameras), size=k, replace=False).tolist())
    return tuple(c for i, c in enumerate(cameras) if i in chosen)


def mask_views(obs: Mapping[str, Any], views: tuple[str, ...]) -> dict[str, Any]:
    """A copy of ``obs`` with the RGB images of ``views`` replaced by zeros (same shape, dtype)."""
    out = dict(obs)
    for cam in views:
        key = RGB_KEYS[cam]
        out[key] = np.zeros_like(obs[key])
    return out


def perturb_step(rng: np.random.Generator) -> int:
    lo, hi = PERTURB_STEPS
    return int(rng.integers(lo, hi + 1))


def _goal_object(task: Task) -> str | None:
    """The object a Place / Cap / Slide-in task puts its object into or onto, when it is an object."""
    for key in ("container", "target"):
        goal = task.params.get(key)
        if goal in OBJECTS:
            return goal
    return None


def _goal_fixture(task: Task) -> str | None:
    if task.obj in FIXTURE_JOINTS:
        return task.obj
    return _TARGET_FIXTURE.get(task.params.get("target"))


def _penetration(world: KitchenWorld, body: int) -> float:
    """Deepest penetration (metres, >= 0) of any contact of ``body`` after a forward pass."""
    world.forward()
    m, d = world.model, world.data
    deepest = 0.0
    for i in range(d.ncon):
        c = d.contact[i]
        if body in (m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]):
            deepest = max(deepest, -float(c.dist))
    return deepest


def perturbation_applied(description: str) -> bool:
    """Whether a row's ``perturbation`` text says the scene was disturbed (not skipped, reached)."""
    text = str(description or "").strip()
    return bool(text) and not text.startswith(NOT_APPLIED)


def _horizontal_away(world: KitchenWorld, pos: np.ndarray) -> float | None:
    """Heading (radians) from the hand to ``pos`` in the table plane; None when the hand is
    right above it (then every direction is as far from the hand)."""
    d = (np.asarray(pos) - world.ee_pos)[:2]
    return float(np.arctan2(d[1], d[0])) if np.linalg.norm(d) > 0.01 else None


def push_object(world: KitchenWorld, name: str, rng: np.random.Generator, tries: int = 8) -> str:
    """Move a free object 2-4 cm away from the hand (within ``PUSH_CONE`` of the hand-to-object
    heading; any heading when the hand is above it), keeping its orientation; returns what was
    done."""
    qadr, dadr = world.ids.joint_qpos(f"{name}_free"), world.ids.joint_dof(f"{name}_free")
    body = world.ids.body(name)
    saved = world.data.qpos[qadr:qadr + 7].copy()
    before = _penetration(world, body)
    heading = _horizontal_away(world, saved[:3])
    for _ in range(tries):
        angle = rng.uniform(-np.pi, np.pi) if heading is None else heading + rng.uniform(-PUSH_CONE, PUSH_CONE)
        dist = rng.uniform(*PUSH_RANGE)
        world.data.qpos[qadr:qadr + 3] = saved[:3] + [dist * np.cos(angle), dist * np.sin(angle), 0.001]
        world.data.qvel[dadr:dadr + 6] = 0.0
        if _penetration(world, body) <= max(MAX_PENETRATION, before + 1e-4):
            return f"push {name} {dist * 100:.1f}cm"
    world.data.qpos[qadr:qadr + 7] = saved
    world.forward()
    return f"skipped: no free spot for {name}"


def away_sign(task: Task, fixture: str, q: float) -> float | None:
    """The direction (+1 / -1) of a move of ``fixture``'s joint, now at ``q``, that takes the
    scene away from ``task``'s goal; None when every move would help (a closed drawer of a
    Slide-Open task that may open either way)."""
    skill = task.skill
    if fixture == "drawer":
        if skill == "Slide-Close":       # the goal is q = 0: any move outwards undoes it
            return float(np.sign(q)) if abs(q) > 1e-3 else None
        direction = task.params.get("direction", 0) if skill == "Slide-Open" else 0
        if direction:
            return -float(direction)
        return -float(np.sign(q)) if abs(q) > 1e-3 else None  # open (either way, or to place into): shut it
    if fixture == "oven":
        return 1.0 if skill == "Flap-Close" else -1.0  # opening, sliding in, placing in: push it shut
    if fixture == "toaster":
        return -1.0                                      # the lever goes down to plunge: lift it
    raise ValueError(f"no fixture joint for {fixture!r}; valid: {sorted(FIXTURE_JOINTS)}")


def nudge_fixture(world: KitchenWorld, task: Task, fixture: str, rng: np.random.Generator) -> str:
    """Nudge ``fixture``'s joint away from ``task``'s goal (``away_sign``); skipped when the
    joint is at its limit that way (never reversed: the other way would help)."""
    joint, (lo, hi), (qmin, qmax) = FIXTURE_JOINTS[fixture]
    q = world.joint(joint)
    sign = away_sign(task, fixture, q)
    if sign is None:
        return f"skipped: every move of {joint} helps {task.name}"
    new = float(np.clip(q + sign * rng.uniform(lo, hi), qmin, qmax))
    if abs(new - q) < lo / 2:
        return f"skipped: {joint} at its limit away from the goal"
    world.set_joint(joint, new)
    world.forward()
    return f"nudge {joint} {new - q:+.3f}"


def perturb(world: KitchenWorld, task: Task, rng: np.random.Generator) -> str:
    """Disturb the scene of ``task`` once (module docstring); returns a short description."""
    obj = task.obj
    if obj in OBJECTS and obj in world.placed and not world.held(obj):
        return push_object(world, obj, rng)
    goal = _goal_object(task)
    if goal is not None and goal in world.placed and not world.held(goal):
        return push_object(world, goal, rng)
    fixture = _goal_fixture(task)
    if fixture is not None:
        return nudge_fixture(world, task, fixture, rng)
    return "skipped: object in hand, goal fixed"
