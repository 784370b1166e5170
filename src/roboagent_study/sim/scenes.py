"""Scenes declared as data: the 10 training scenes, the unseen L2 looks and the L4 kitchen,
and the held-out looks in words (``held_out_appearance``).

A scene is applied at reset through model fields (materials, lights, fixture placement), so
every scene and level shares one compiled model.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Scene:
    """One kitchen look and layout.

    name: identifier stored with every demonstration (``scene_k``).
    table, wall: material names from ``kitchen.SURFACE_MATERIALS``.
    light: (key light intensity, key light x offset, key light y offset).
    fixtures: body name -> (dx, dy) offset from the default layout, metres.
    distractors: objects placed on free table spots when a task leaves room.
    mirror: swap the drawer cabinet and the oven sides (the L4 kitchen's other layout).
    """

    name: str
    table: str
    wall: str
    light: tuple[float, float, float] = (0.7, 0.0, 0.0)
    fixtures: dict = field(default_factory=dict)
    distractors: tuple[str, ...] = ()
    mirror: bool = False


TRAIN_SCENES: tuple[Scene, ...] = (
    Scene("scene_1", "table_wood", "wall_cream"),
    Scene("scene_2", "table_white", "wall_cream", (0.8, 0.2, 0.1), {"cabinet": (0.02, 0.0)}),
    Scene("scene_3", "table_grey", "wall_blue", (0.6, -0.2, 0.0), {"oven": (0.02, -0.02)}, ("d_train_0",)),
    Scene("scene_4", "table_beige", "wall_tiles", (0.75, 0.0, 0.3), {"toaster": (0.02, -0.03)}),
    Scene("scene_5", "table_wood", "wall_blue", (0.65, 0.3, -0.2), {"cabinet": (-0.02, 0.02)}, ("d_train_1",)),
    Scene("scene_6", "table_white", "wall_tiles", (0.7, -0.3, 0.2), {"oven": (-0.02, 0.02)}),
    Scene("scene_7", "table_grey", "wall_cream", (0.85, 0.1, -0.3), {"wipe_area": (0.02, 0.0)}, ("d_train_0", "d_train_1")),
    Scene("scene_8", "table_beige", "wall_blue", (0.6, 0.0, 0.0), {"cabinet": (0.0, -0.02), "oven": (0.0, 0.02)}),
    Scene("scene_9", "table_wood", "wall_tiles", (0.7, 0.2, 0.3), {"toaster": (-0.02, 0.02)}, ("d_train_1",)),
    Scene("scene_10", "table_grey", "wall_cream", (0.8, -0.1, -0.1), {"cabinet": (0.02, 0.02), "oven": (0.02, 0.0)}),
)

#: L2: unseen backgrounds (materials never used in training) and unseen distractors.
L2_TABLES = ("new_table_red", "new_table_green", "new_table_stripes")
L2_WALLS = ("new_wall_purple", "new_wall_tiles")
L2_DISTRACTORS = ("d_new_0", "d_new_1", "d_new_2", "d_new_3")

#: L4: a kitchen never seen: the cabinet and the oven swap sides, new textures and light.
L4_SCENE = Scene("kitchen_l4", "new_table_stripes", "new_wall_purple", (0.55, 0.3, 0.3),
                 {"cabinet": (0.02, 0.0), "oven": (-0.02, 0.0), "toaster": (0.0, 0.0)}, (), mirror=True)

SCENES = {s.name: s for s in TRAIN_SCENES + (L4_SCENE,)}

#: L3: objects of new appearance, in plain colour and material words (the augmentation prompt
#: banks must share none of them). The toast is the plasticity task's object, seen in its
#: training data: at L3 it takes the look ``L3_RECOLOURS`` gives it. Their colours are families the
#: L2 looks already hold out, so the prompt banks keep black, brown, grey and beige.
L3_OBJECT_APPEARANCES = {
    "banana": "a yellow banana",
    "watermelon": "a red watermelon slice with a green rind",
    "pot": "a green enamel pot",
    "sponge": "a yellow foam sponge with a green scouring pad",
    "toast": "a slice of purple ube bread",
}
#: Geom colours (RGBA) of the L3 look of objects that training shows in another look.
L3_RECOLOURS = {"toast": {"toast_body": (0.45, 0.22, 0.52, 1.0), "toast_crust": (0.40, 0.15, 0.45, 1.0)}}
#: The objects of new appearance that only the L3 tasks (and the plasticity task at L3) show.
L3_OBJECTS = tuple(L3_OBJECT_APPEARANCES)

#: Each held-out look in words: its colours, pattern and material, as a person would name them
#: (``kitchen.SURFACE_MATERIALS`` and ``kitchen._add_objects`` build them). The augmentation's
#: prompt banks must name none of these colours, materials or things, or the L2-L4 gains of
#: augmentation would be measured on looks it was told to paint
#: (``tests/augment/test_held_out_prompts.py`` checks both).
APPEARANCE = {
    "new_table_red": "a red checkered table",
    "new_table_green": "a plain green table",
    "new_table_stripes": "a blue and yellow striped table",
    "new_wall_purple": "a plain purple wall",
    "new_wall_tiles": "teal and white tiles",
    "d_new_0": "an orange fruit",
    "d_new_1": "a blue bottle",
    "d_new_2": "a pink brick",
    "d_new_3": "a cyan pill box",
    **L3_OBJECT_APPEARANCES,
}


def held_out_appearance() -> dict[str, list[str]]:
    """The looks no training scene shows, by level, in words (``APPEARANCE``):
    L2 backgrounds and distractors, L3 objects, the L4 kitchen."""
    l4 = [APPEARANCE[L4_SCENE.table], APPEARANCE[L4_SCENE.wall]]
    if L4_SCENE.mirror:
        l4.append("the drawer cabinet and the oven on swapped sides")
    return {
        "L2 backgrounds": [APPEARANCE[m] for m in (*L2_TABLES, *L2_WALLS)],
        "L2 distractors": [APPEARANCE[d] for d in L2_DISTRACTORS],
        "L3 objects": [APPEARANCE[o] for o in L3_OBJECTS],
        "L4 kitchen": l4,
    }
