"""The report's protocol sections list what they are given, and compute their means from it."""

from roboagent_study.analysis.protocol import held_out_markdown, mask_iou_markdown
from roboagent_study.sim.scenes import held_out_appearance


def test_held_out_section_lists_every_look_and_prompt():
    md = held_out_markdown(("grey granite", "black stone"), ("a grey ceramic object",))
    for group, looks in held_out_appearance().items():
        assert f"**{group}**" in md and all(look in md for look in looks)
    assert "**background prompts** (2): grey granite; black stone" in md
    assert "**object prompts** (1): a grey ceramic object" in md


def test_mask_iou_section_means_each_column():
    md = mask_iou_markdown({"a": 0.2, "b": 0.4}, {"a": 0.6, "b": 0.8, "c": 1.0})
    rows = {ln.split("|")[1].strip(): [c.strip() for c in ln.strip("|").split("|")[1:]]
            for ln in md.splitlines() if ln.startswith("| ") and "---" not in ln}
    assert rows["a"] == ["0.20", "0.60"] and rows["c"] == ["", "1.00"]
    assert rows["**mean**"] == ["0.30", "0.80"]
