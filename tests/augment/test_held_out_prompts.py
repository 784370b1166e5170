"""The augmentation's prompt banks name nothing the evaluation holds out (issue 17, point 6).

The held-out looks (``sim.scenes.held_out_appearance``: L2 backgrounds and distractors, L3
objects, the L4 kitchen) are written in words; those words must describe what the simulator
really shows (checked against the model's colours), and no prompt may share a colour, a
material or a thing with them. The vocabularies are explicit here, wider than the procedural
inpainter's own (a diffusion inpainter understands every word).
"""

import re

import cv2
import mujoco
import numpy as np
import pytest

from roboagent_study.augment.config import DEFAULT_OBJECT_PROMPTS, DEFAULT_PROMPTS
from roboagent_study.augment.inpaint import COLOURS, MATERIALS, parse_prompt
from roboagent_study.sim.kitchen import SURFACE_MATERIALS
from roboagent_study.sim.scenes import APPEARANCE, L2_DISTRACTORS, L2_TABLES, L2_WALLS, L3_OBJECTS, L3_RECOLOURS, \
    L4_SCENE, held_out_appearance

#: Colour words by family: a held-out colour rules out its whole family ("crimson" is a red).
COLOUR_FAMILIES = {
    "red": ("red", "crimson", "scarlet", "maroon", "burgundy", "cherry", "ruby"),
    "orange": ("orange", "tangerine", "amber", "apricot", "peach", "coral", "copper", "rust"),
    "yellow": ("yellow", "lemon", "mustard", "golden", "gold", "ochre"),
    "green": ("green", "lime", "olive", "emerald", "mint", "sage", "jade"),
    "teal": ("teal", "cyan", "turquoise", "aqua", "aquamarine"),
    "blue": ("blue", "navy", "azure", "cobalt", "indigo", "sky"),
    "purple": ("purple", "violet", "lilac", "lavender", "mauve", "plum"),
    "pink": ("pink", "magenta", "fuchsia", "rose"),
    "brown": ("brown", "chocolate", "tan", "chestnut", "mahogany", "bronze"),
    "beige": ("beige", "cream", "ivory", "sand", "khaki"),
    "white": ("white", "snow"),
    "grey": ("grey", "gray", "silver", "charcoal", "slate"),
    "black": ("black", "ebony"),
}
#: Material and pattern words by family ("tiles" rules out "mosaic"; a brick is laid like tiles).
MATERIAL_FAMILIES = {
    "tiles": ("tile", "tiles", "tiled", "mosaic", "brick", "bricks"),
    "checker": ("checkered", "checkerboard", "chequered", "checks", "plaid", "gingham", "tartan"),
    "stripes": ("striped", "stripes", "stripe", "pinstripe"),
    "fruit": ("fruit", "fruits", "apples", "oranges", "berries", "lemons", "vegetables"),
    "plain": ("plain", "flat", "painted", "matte"),
    "wood": ("wood", "wooden", "oak", "walnut", "pine", "bamboo", "plank", "planks", "parquet"),
    "stone": ("marble", "granite", "stone", "quartz", "concrete", "slate"),
    "cloth": ("cloth", "fabric", "towel", "linen", "cotton", "carpet", "rug", "denim", "felt", "velvet"),
    "dots": ("dotted", "polka", "spotted", "dots"),
    "metal": ("metal", "metallic", "steel", "aluminium", "chrome", "brushed"),
    "ceramic": ("ceramic", "porcelain", "glass", "plastic"),
}
#: Words of a held-out entry that name no look (a prompt may use them).
GENERIC = {"a", "an", "and", "the", "with", "on", "of", "table", "wall", "object", "slice", "sides", "swapped",
           "drawer", "cabinet", "oven"}


def _words(text: str) -> set[str]:
    return set(re.findall(r"[a-z]+", text.lower()))


def _family(word: str, families: dict) -> str | None:
    return next((f for f, members in families.items() if word in members), None)


def _held_out_words() -> tuple[set[str], set[str], set[str]]:
    """(colour families, material families, other look words) of every held-out entry."""
    colours, materials, things = set(), set(), set()
    for entries in held_out_appearance().values():
        for entry in entries:
            for w in _words(entry) - GENERIC:
                if (f := _family(w, COLOUR_FAMILIES)) is not None:
                    colours.add(f)
                if (f := _family(w, MATERIAL_FAMILIES)) is not None:
                    materials.add(f)
                things.add(w)
    return colours, materials, things


def test_vocabularies_cover_the_inpainters_words():
    """Every colour and material word the procedural inpainter knows has a family here."""
    assert all(_family(w, COLOUR_FAMILIES) for w in COLOURS), [w for w in COLOURS if not _family(w, COLOUR_FAMILIES)]
    missing = [w for w in MATERIALS if not _family(w, MATERIAL_FAMILIES)]
    assert not missing


def test_held_out_lists_cover_every_unseen_look():
    lists = held_out_appearance()
    assert set(lists) == {"L2 backgrounds", "L2 distractors", "L3 objects", "L4 kitchen"}
    assert len(lists["L2 backgrounds"]) == len(L2_TABLES) + len(L2_WALLS)
    assert len(lists["L2 distractors"]) == len(L2_DISTRACTORS) and len(lists["L3 objects"]) == len(L3_OBJECTS)
    assert APPEARANCE[L4_SCENE.table] in lists["L4 kitchen"] and APPEARANCE[L4_SCENE.wall] in lists["L4 kitchen"]
    # Every unseen surface material is listed.
    new = {m for m, (kind, *_) in SURFACE_MATERIALS.items() if kind == "new"}
    assert new <= set(L2_TABLES) | set(L2_WALLS) | {L4_SCENE.table, L4_SCENE.wall}


def _nearest_family(rgb) -> str:
    lab = lambda c: cv2.cvtColor(np.float32([[c]]), cv2.COLOR_RGB2LAB)[0, 0]  # noqa: E731
    word = min(COLOURS, key=lambda w: float(np.linalg.norm(lab(rgb) - lab(COLOURS[w]))))
    return _family(word, COLOUR_FAMILIES)


def _described_families(name: str) -> set[str]:
    return {f for w in _words(APPEARANCE[name]) if (f := _family(w, COLOUR_FAMILIES))}


def test_held_out_words_name_the_colours_the_simulator_shows():
    """The words are what a reader sees: each colour of a held-out surface, and of every
    sizeable part of a held-out object, is named (its nearest named colour's family)."""
    from roboagent_study.sim.world import KitchenWorld

    for name in (*L2_TABLES, *L2_WALLS):
        _, _, rgb1, rgb2 = SURFACE_MATERIALS[name]
        for rgb in filter(None, (rgb1, rgb2)):
            assert _nearest_family(rgb) in _described_families(name), (name, rgb, APPEARANCE[name])
    m = KitchenWorld().model
    for name in (*L2_DISTRACTORS, *L3_OBJECTS):
        geoms = np.flatnonzero(m.geom_bodyid == mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name))
        size = m.geom_rbound[geoms] ** 3   # bounding-sphere volume, up to a constant
        for g, v in zip(geoms, size):
            if v >= 0.2 * size.max():  # a tip or a tag is a detail
                # an object training shows in another look takes its L3 colours at L3
                rgb = tuple(L3_RECOLOURS.get(name, {}).get(m.geom(g).name, m.geom_rgba[g])[:3])
                assert _nearest_family(rgb) in _described_families(name), (name, m.geom(g).name, rgb)


@pytest.mark.parametrize("bank", [DEFAULT_PROMPTS, DEFAULT_OBJECT_PROMPTS], ids=["background", "object"])
def test_prompt_banks_share_nothing_with_the_held_out_looks(bank):
    colours, materials, things = _held_out_words()
    held_entries = {e for entries in held_out_appearance().values() for e in entries}
    assert {"red", "blue", "yellow", "green", "tiles", "checker", "stripes"} <= colours | materials  # sanity
    for prompt in bank:
        assert prompt not in held_entries
        words = _words(prompt)
        shared = {w for w in words if _family(w, COLOUR_FAMILIES) in colours}
        shared |= {w for w in words if _family(w, MATERIAL_FAMILIES) in materials}
        shared |= words & things
        assert not shared, f"prompt {prompt!r} names held-out looks: {sorted(shared)}"


@pytest.mark.parametrize("bank", [DEFAULT_PROMPTS, DEFAULT_OBJECT_PROMPTS], ids=["background", "object"])
def test_prompt_banks_still_paint_varied_looks(bank):
    specs = [parse_prompt(p) for p in bank]
    assert len({s.pattern for s in specs}) >= 4
    primaries = {tuple(round(c, 2) for c in s.primary) for s in specs}
    assert len(primaries) >= 5
    lightness = [float(np.mean(s.primary)) for s in specs]
    assert max(lightness) - min(lightness) > 0.6  # from black to cream
