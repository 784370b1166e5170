"""The task suite: 12 skills, 38 training tasks, 6 activities, and the held-out tasks.

A *task* is one skill on one object in a context ("Pick Butter"); an *activity* is a sequence
of tasks. Each task declares its initial-state sampler (``setup``), its success predicate
(computed from simulator state only) and its horizon in 5 Hz steps.

This module is the registry; the pieces a task is made of live beside it, one job each:
``geometry`` (table spots, fixture footprints, the oven frame), ``starts`` (start-state
samplers), ``success`` (success predicates). Start states of mid-activity tasks equal what the
previous task leaves behind, and the experts are closed-loop, so any task's end state is a
valid start for the next (``tests/sim/test_sim_activities.py`` plays every activity).

Instruction sentences are those of the released MT-ACT task list where a task matches one.
Of the release's 38 entries, "Flap close" duplicates "Flap close oven door", "Place bowl on
the table" is replaced by the activity table's "Place bowl in the drawer" (Stow Bowl), and
"Cap lid on the mug with a bowl on the table" is left out to make room for the activity
table's Slide-In / Slide-Out Bowl and Pick Bowl (from the table), which the release lacks.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable

from .kitchen import DRAWER_TRAVEL
from .starts import (bowl_setup, cleaning_setup, drawer_item_setup, drawer_setup, oven_setup, table_object_setup,
                     tea_setup, toaster_setup, wipe_setup)
from .success import (door_closed, door_opened, drawer_closed, drawer_opened, in_container, in_drawer, in_oven,
                      lever_pressed, lid_off, lid_on, on_table, out_of_oven, picked, track_release, track_wipe,
                      wiped)

SKILLS = ("Slide-Open", "Slide-Close", "Flap-Open", "Flap-Close", "Cap", "Uncap", "Pick", "Place",
          "Wipe", "Plunge", "Slide-in", "Slide-out")
SPLITS = ("train", "L3", "L4", "plasticity")
LEVELS = ("train", "L1", "L2", "L3", "L4")
ACTIVITIES = {
    "heat_soup": ("flap_open_oven", "pick_bowl_table", "slide_in_bowl", "flap_close_oven"),
    "serve_soup": ("flap_open_oven", "pick_bowl_oven", "slide_out_bowl", "flap_close_oven"),
    "baking_prep": ("slide_open_drawer", "pick_butter_drawer", "place_butter_table", "slide_close_drawer"),
    "making_tea": ("uncap_jar", "place_lid_table", "pick_teabag_jar", "place_teabag_mug", "pick_lid_table",
                   "cap_jar"),
    "cleaning_up": ("pick_lid_table", "cap_jar", "slide_close_drawer", "flap_close_oven", "pick_towel_oven",
                    "wipe_counter_r2l"),
    "stow_bowl": ("slide_open_drawer", "pick_bowl_table", "place_bowl_drawer", "slide_close_drawer"),
}
ACTIVITY_TITLES = {"heat_soup": "Heat Soup", "serve_soup": "Serve Soup", "baking_prep": "Baking Prep",
                   "making_tea": "Making Tea", "cleaning_up": "Cleaning Up", "stow_bowl": "Stow Bowl"}

#: Minimum evaluation horizon (5 Hz steps) per skill, from the experts' longest demonstrations.
SKILL_HORIZON = {"Slide-Open": 45, "Slide-Close": 45, "Flap-Open": 65, "Flap-Close": 70, "Plunge": 40,
                 "Pick": 45, "Place": 55, "Wipe": 75, "Slide-in": 60, "Slide-out": 60, "Cap": 40, "Uncap": 40}


@dataclass(frozen=True)
class Task:
    """One task of the suite.

    name: identifier (snake case), also the RoboSet folder name in Title_Case.
    skill: one of ``SKILLS``.  obj: the object or fixture acted on.
    instruction: the language instruction the policy is conditioned on.
    activities: activities the task belongs to.  split: train / L3 / L4 / plasticity.
    horizon: steps (5 Hz) an evaluation rollout gets.
    setup: ``(world, rng, jitter) -> state`` places everything; ``jitter`` scales pose noise.
    success: ``(world, state) -> bool`` from simulator state.
    update: optional ``(world, state) -> None`` run after every step (the wiped area; where a
        placing skill's hand let its object go, ``PLACING_SKILLS``).
    params: what the expert needs to know (direction, target region, ...).
    scene: a fixed scene name (the L4 kitchen) or None for the level's scene sampler.
    """

    name: str
    skill: str
    obj: str
    instruction: str
    activities: tuple[str, ...]
    split: str
    horizon: int
    setup: Callable
    success: Callable
    update: Callable | None = None
    params: dict = field(default_factory=dict)
    scene: str | None = None

    @property
    def folder_name(self) -> str:
        return "_".join(w.capitalize() for w in self.name.split("_"))


# --------------------------------------------------------------------------------------
# the registry
#: Skills that set their object down: success asks where the hand let it go (``track_release``).
PLACING_SKILLS = ("Place", "Cap", "Slide-in", "Slide-out")


def _task(name, skill, obj, instruction, horizon, setup, success, activities=(), split="train", **kw):
    if skill in PLACING_SKILLS:
        kw.setdefault("update", track_release(obj))
    return Task(name, skill, obj, instruction, tuple(activities), split, horizon, setup, success, **kw)


def _points(obj: str) -> tuple[str, str]:
    """The sites of a bowl-shaped object that must all be inside (or out of) the oven."""
    return f"{obj}_center", f"{obj}_grasp"


def _build_registry() -> dict[str, Task]:
    t = []
    # Drawer (released sentences 1-10). direction: -1 = towards the robot's right (-y).
    for d, side in ((-1, "l2r"), (1, "r2l")):
        words = "from left to right" if d == -1 else "from right to left"
        t.append(_task(f"slide_open_drawer_{side}", "Slide-Open", "drawer", f"Slide open drawer {words}", 25,
                       drawer_setup(0.0), drawer_opened(d), params={"direction": d}))
        t.append(_task(f"slide_close_drawer_{side}", "Slide-Close", "drawer", f"Slide close drawer {words}", 25,
                       drawer_setup(-d * (DRAWER_TRAVEL - 0.01)), drawer_closed, params={"direction": d}))
    t.append(_task("slide_open_drawer_l2r_bowl", "Slide-Open", "drawer",
                   "Slide open drawer from left to right with a bowl on the table", 25,
                   drawer_setup(0.0, ("bowl",)), drawer_opened(-1), params={"direction": -1}))
    t.append(_task("slide_open_drawer_r2l_plate", "Slide-Open", "drawer",
                   "Slide open drawer from right to left with a plate on the table", 25,
                   drawer_setup(0.0, ("plate",)), drawer_opened(1), params={"direction": 1}))
    t.append(_task("slide_close_drawer_l2r_plate", "Slide-Close", "drawer",
                   "Slide close drawer from left to right with a plate on the table", 25,
                   drawer_setup(DRAWER_TRAVEL - 0.01, ("plate",)), drawer_closed, params={"direction": -1}))
    t.append(_task("slide_close_drawer_r2l_bowl", "Slide-Close", "drawer",
                   "Slide close drawer from right to left with a bowl on the table", 25,
                   drawer_setup(-(DRAWER_TRAVEL - 0.01), ("bowl",)), drawer_closed, params={"direction": 1}))
    t.append(_task("slide_open_drawer", "Slide-Open", "drawer", "Slide open drawer", 25,
                   drawer_setup(0.0, butter=True), drawer_opened(0), ("baking_prep", "stow_bowl"),
                   params={"direction": 0}))
    t.append(_task("slide_close_drawer", "Slide-Close", "drawer", "Slide close drawer", 25,
                   drawer_setup("open"), drawer_closed, ("baking_prep", "cleaning_up", "stow_bowl"),
                   params={"direction": 0}))
    # Butter (11, 12)
    t.append(_task("pick_butter_drawer", "Pick", "butter", "Pick butter from the drawer", 25,
                   drawer_item_setup("butter", held=False), picked("butter"), ("baking_prep",)))
    t.append(_task("place_butter_table", "Place", "butter", "Place butter on the table", 25,
                   drawer_item_setup("butter", held=True), on_table("butter"), ("baking_prep",),
                   params={"target": "table"}))
    # Oven (13, 14, 32-35)
    t.append(_task("flap_open_oven", "Flap-Open", "oven", "Flap open oven door", 30,
                   oven_setup(0.0, bowl="table"), door_opened, ("heat_soup", "serve_soup")))
    t.append(_task("flap_close_oven", "Flap-Close", "oven", "Flap close oven door", 30,
                   oven_setup("open", bowl="oven"), door_closed, ("heat_soup", "serve_soup", "cleaning_up")))
    t.append(_task("flap_open_oven_towel", "Flap-Open", "oven", "Flap open oven door with a towel on it", 30,
                   oven_setup(0.0, towel_on_top=True), door_opened))
    t.append(_task("flap_close_oven_towel", "Flap-Close", "oven", "Flap close oven door with a towel on it", 30,
                   oven_setup("open", towel_on_top=True), door_closed))
    t.append(_task("flap_open_oven_bowl", "Flap-Open", "oven", "Flap open oven door with a bowl on it", 30,
                   oven_setup(0.0, bowl_on_top=True), door_opened))
    t.append(_task("flap_close_oven_bowl", "Flap-Close", "oven", "Flap close oven door with a bowl on it", 30,
                   oven_setup("open", bowl_on_top=True), door_closed))
    # Toaster (16)
    t.append(_task("plunge_toaster", "Plunge", "toaster", "Plunge toaster", 20, toaster_setup, lever_pressed))
    # Towel and wiping (17-19)
    t.append(_task("pick_towel_oven", "Pick", "towel", "Pick towel from the oven", 25,
                   oven_setup(0.0, towel_on_top=True), picked("towel"), ("cleaning_up",)))
    for d, side, words in ((1, "r2l", "from right to left"), (-1, "l2r", "from left to right")):
        t.append(_task(f"wipe_counter_{side}", "Wipe", "towel", f"Wipe counter {words}", 35,
                       wipe_setup(d), wiped(d), ("cleaning_up",) if side == "r2l" else (),
                       update=track_wipe("towel"), params={"direction": d}))
    # Bowl (20 and the activity table's bowl tasks)
    t.append(_task("pick_bowl_oven", "Pick", "bowl", "Pick bowl from the oven", 25,
                   bowl_setup("oven", held=False), picked("bowl", 0.01), ("serve_soup",)))
    t.append(_task("pick_bowl_table", "Pick", "bowl", "Pick bowl from the table", 25,
                   bowl_setup("table", held=False), picked("bowl"), ("heat_soup", "stow_bowl")))
    t.append(_task("slide_in_bowl", "Slide-in", "bowl", "Slide bowl into the oven", 35,
                   bowl_setup("table", held=True), in_oven("bowl", _points("bowl"), slid=True), ("heat_soup",)))
    t.append(_task("slide_out_bowl", "Slide-out", "bowl", "Slide bowl out of the oven", 35,
                   bowl_setup("oven", held=True), out_of_oven("bowl", _points("bowl")), ("serve_soup",)))
    t.append(_task("place_bowl_drawer", "Place", "bowl", "Place bowl in the drawer", 30,
                   bowl_setup("table", held=True, oven_open=False, drawer_open=True), in_drawer("bowl"),
                   ("stow_bowl",), params={"target": "drawer"}))
    # Lids, jar, mug, tea (22-29, 36)
    t.append(_task("uncap_jar", "Uncap", "jar_lid", "Uncap lid from the jar", 25,
                   tea_setup(jar_lid_on=True), lid_off("jar_lid", "jar"), ("making_tea",),
                   params={"container": "jar"}))
    t.append(_task("uncap_mug", "Uncap", "mug_lid", "Uncap lid from the mug", 25,
                   tea_setup(jar_lid_on=False, mug_lid_on=True, teabag="none"), lid_off("mug_lid", "mug"),
                   params={"container": "mug"}))
    t.append(_task("cap_jar", "Cap", "jar_lid", "Cap lid on the jar", 30,
                   tea_setup(jar_lid_on=False, teabag="mug", lid_on_table="jar_lid", held="jar_lid"),
                   lid_on("jar_lid", "jar"), ("making_tea", "cleaning_up"), params={"container": "jar"}))
    t.append(_task("cap_mug", "Cap", "mug_lid", "Cap lid on the mug", 30,
                   tea_setup(jar_lid_on=False, teabag="mug", lid_on_table="mug_lid", held="mug_lid"),
                   lid_on("mug_lid", "mug"), params={"container": "mug"}))
    t.append(_task("cap_jar_bowl", "Cap", "jar_lid", "Cap lid on the jar with a bowl on the table", 30,
                   tea_setup(jar_lid_on=False, teabag="none", lid_on_table="jar_lid", held="jar_lid",
                             context=("bowl",)), lid_on("jar_lid", "jar"), params={"container": "jar"}))
    t.append(_task("place_lid_table", "Place", "jar_lid", "Place lid on the table", 30,
                   tea_setup(jar_lid_on=True, held="jar_lid"), on_table("jar_lid"), ("making_tea",),
                   params={"target": "table"}))
    t.append(_task("pick_lid_table", "Pick", "jar_lid", "Pick lid from the table", 25,
                   tea_setup(jar_lid_on=False, teabag="mug", lid_on_table="jar_lid"), picked("jar_lid"),
                   ("making_tea", "cleaning_up")))
    t.append(_task("pick_teabag_jar", "Pick", "teabag", "Pick teabag from the jar", 25,
                   tea_setup(jar_lid_on=False, lid_on_table="jar_lid"), picked("teabag", 0.06), ("making_tea",)))
    t.append(_task("place_teabag_mug", "Place", "teabag", "Place teabag in the mug", 30,
                   tea_setup(jar_lid_on=False, lid_on_table="jar_lid", held="teabag"),
                   in_container("teabag", "mug", 0.038), ("making_tea",), params={"target": "mug"}))
    # Cup (30, 31)
    t.append(_task("pick_cup_table", "Pick", "cup", "Pick cup from the table", 25,
                   table_object_setup("cup"), picked("cup")))
    t.append(_task("place_cup_drawer", "Place", "cup", "Place cup in the drawer", 30,
                   table_object_setup("cup", held=True, drawer_open=True), in_drawer("cup"),
                   params={"target": "drawer"}))
    # Held-out (L3): new object-skill combinations with objects of new appearance
    # (sim.scenes.L3_OBJECT_APPEARANCES): 9 tasks over 5 skills.
    for obj, word in (("banana", "banana"), ("watermelon", "watermelon slice")):
        t.append(_task(f"pick_{obj}_drawer", "Pick", obj, f"Pick {word} from the drawer", 25,
                       drawer_item_setup(obj, held=False), picked(obj), split="L3"))
        t.append(_task(f"place_{obj}_table", "Place", obj, f"Place {word} on the table", 25,
                       drawer_item_setup(obj, held=True), on_table(obj), split="L3", params={"target": "table"}))
    t.append(_task("pick_pot_table", "Pick", "pot", "Pick pot from the table", 25,
                   bowl_setup("table", held=False, obj="pot"), picked("pot"), split="L3"))
    t.append(_task("slide_in_pot", "Slide-in", "pot", "Slide pot into the oven", 35,
                   bowl_setup("table", held=True, obj="pot"), in_oven("pot", _points("pot"), slid=True), split="L3"))
    t.append(_task("slide_out_pot", "Slide-out", "pot", "Slide pot out of the oven", 35,
                   bowl_setup("oven", held=True, obj="pot"), out_of_oven("pot", _points("pot")), split="L3"))
    for d, side, words in ((1, "r2l", "from right to left"), (-1, "l2r", "from left to right")):
        t.append(_task(f"wipe_counter_sponge_{side}", "Wipe", "sponge", f"Wipe counter with the sponge {words}", 35,
                       wipe_setup(d, "sponge"), wiped(d), split="L3", update=track_wipe("sponge"),
                       params={"direction": d}))
    # L4: training tasks in a kitchen never seen.
    for base in ("flap_open_oven", "slide_open_drawer", "pick_butter_drawer"):
        b = next(x for x in t if x.name == base)
        t.append(Task(f"l4_{base}", b.skill, b.obj, b.instruction, (), "L4", b.horizon, b.setup, b.success,
                      b.update, dict(b.params), scene="kitchen_l4"))
    # Plasticity: the new task learned by fine-tuning.
    t.append(_task("place_toast_oven", "Place", "toast", "Place toast in the toaster oven", 35,
                   table_object_setup("toast", held=True, center=(0.50, 0.02), oven_open=True),
                   in_oven("toast", ("toast_center",)), split="plasticity", params={"target": "oven"}))
    # Activity membership comes from ACTIVITIES alone (one source of truth); every horizon leaves
    # a policy at least ~1.3x the expert's longest demonstration of the skill.
    t = [replace(x, activities=tuple(a for a, names in ACTIVITIES.items() if x.name in names),
                 horizon=max(x.horizon, SKILL_HORIZON[x.skill])) for x in t]
    reg = {x.name: x for x in t}
    if len(reg) != len(t):
        raise AssertionError("duplicate task names")
    return reg


TASKS: dict[str, Task] = _build_registry()

#: Activities whose start is not simply their first task's start state: Cleaning Up begins with
#: the kitchen left in use (drawer and oven open, a lid off its jar, the towel on the oven).
ACTIVITY_STARTS: dict[str, Callable] = {
    "cleaning_up": cleaning_setup(),
    # Stow Bowl: the drawer shut, the bowl on the table clear of the drawer's path.
    "stow_bowl": drawer_setup(0.0, ("bowl",), direction=1, bowl_at=(0.50, -0.03)),
    # Serve Soup: the soup is in the closed oven.
    "serve_soup": oven_setup(0.0, bowl="oven"),
}


def activity_start(activity: str) -> Callable:
    """The initial-state sampler of a whole-activity episode."""
    if activity not in ACTIVITIES:
        raise ValueError(f"unknown activity {activity!r}; valid: {sorted(ACTIVITIES)}")
    return ACTIVITY_STARTS.get(activity, TASKS[ACTIVITIES[activity][0]].setup)


def get_task(name: str) -> Task:
    if name not in TASKS:
        raise ValueError(f"unknown task {name!r}; valid tasks: {sorted(TASKS)}")
    return TASKS[name]


def tasks_in_split(split: str) -> list[str]:
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; valid: {SPLITS}")
    return [n for n, t in TASKS.items() if t.split == split]


TRAIN_TASKS = tuple(tasks_in_split("train"))
