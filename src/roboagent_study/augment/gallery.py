"""The images behind the paper's augmentation figure, saved as a result table.

A gallery holds one frame of one camera: the original, and the same frame repainted from several
prompts in each mode -- (a) the scene around the robot changing (background mode), (b) the
interaction object changing (object mode). ``analysis.augmentation_figs.fig_augmentation``
draws it; it is saved as ``.npz`` so the figure is redrawn without re-running the augmenter.
"""

from __future__ import annotations

import dataclasses
import io
import json
import os
from pathlib import Path

import numpy as np

from ..data.files import write_bytes_atomic
from .config import AugmentConfig
from .pipeline import Backends, analyse_trial, augment_copy


def make_gallery(trial, cfg: AugmentConfig, backends: Backends, trajectory_id: str, frame: int | None = None,
                 cameras: tuple[str, ...] = ("left",), background_prompts=None, object_prompts=None) -> dict:
    """``{"cameras", "frame", "original": {cam: img}, "background": [(prompt, {cam: img})],
    "object": [(prompt, {cam: img})]}`` for one frame; prompts default to the config's banks
    (the first four). Every background region is repainted here so the change is visible.
    ``frame=None``: the frame where the interaction object shows most in ``cameras``."""
    if frame is not None and not 0 <= frame < trial.num_steps:
        raise ValueError(f"frame {frame} is outside the trial's {trial.num_steps} steps")
    analysis = analyse_trial(trial, backends, cfg)
    if frame is None:
        area = sum(analysis.cameras[c].obj.reshape(trial.num_steps, -1).sum(1) for c in cameras)
        frame = int(np.argmax(area))
    out = {"cameras": list(cameras), "frame": int(frame),
           "original": {c: trial.rgb(c)[frame] for c in cameras}, "background": [], "object": []}
    for mode, prompts in (("background", background_prompts or cfg.prompts[:4]),
                          ("object", object_prompts or cfg.object_prompts[:4])):
        for p in prompts:
            bank = {"prompts": (p,)} if mode == "background" else {"object_prompts": (p,)}
            c = dataclasses.replace(cfg, modes=(mode,), background_fraction=1.0, **bank)
            res = augment_copy(trial, analysis, backends, c, trajectory_id, 0, frames=[frame])
            out[mode].append((p, {cam: res.trial.rgb(cam)[frame] for cam in cameras}))
    return out


def save_gallery(path: str | os.PathLike, gallery: dict) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {f"original/{c}": im for c, im in gallery["original"].items()}
    meta = {"cameras": gallery["cameras"], "frame": gallery["frame"], "background": [], "object": []}
    for mode in ("background", "object"):
        for i, (prompt, ims) in enumerate(gallery[mode]):
            meta[mode].append(prompt)
            arrays.update({f"{mode}/{i}/{c}": im for c, im in ims.items()})
    buf = io.BytesIO()   # np.savez dates every entry 1980-01-01: the same gallery gives the same bytes
    np.savez_compressed(buf, meta=np.array(json.dumps(meta, sort_keys=True)), **arrays)
    return write_bytes_atomic(path, buf.getvalue())


def load_gallery(path: str | os.PathLike) -> dict:
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no gallery at {path}")
    z = np.load(path)
    meta = json.loads(str(z["meta"]))
    cams = meta["cameras"]
    g = {"cameras": cams, "frame": meta["frame"], "original": {c: z[f"original/{c}"] for c in cams}}
    for mode in ("background", "object"):
        g[mode] = [(p, {c: z[f"{mode}/{i}/{c}"] for c in cams}) for i, p in enumerate(meta[mode])]
    return g
