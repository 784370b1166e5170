"""The gallery archive (results/augmentation/gallery.npz) is the same bytes for the same gallery,
whenever it is written, and reads back."""

import time

import numpy as np

from roboagent_study.augment.gallery import load_gallery, save_gallery


def test_the_gallery_archive_carries_no_date(tmp_path, monkeypatch):
    im = np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3)
    gallery = {"cameras": ["left"], "frame": 4, "original": {"left": im},
               "background": [("grey granite", {"left": im + 1})], "object": [("a red cup", {"left": im + 2})]}
    first = save_gallery(tmp_path / "a.npz", gallery).read_bytes()
    later = time.localtime(time.time() + 10 * 365 * 86400)   # ten years on: a zip entry dated now would differ
    monkeypatch.setattr(time, "localtime", lambda *_a: later)
    monkeypatch.setattr(time, "time", lambda: time.mktime(later))
    assert save_gallery(tmp_path / "b.npz", gallery).read_bytes() == first
    back = load_gallery(tmp_path / "b.npz")
    assert back["frame"] == 4 and back["object"][0][0] == "a red cup"
    assert back["background"][0][1]["left"].tobytes() == (im + 1).tobytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.npz", "b.npz"]   # atomic: no temporary left
