"""Rollout videos: the four views side by side, the instruction and the outcome written above.

Frames show what the policy received (blocked views are black). Each recorded episode gives an
MP4 (imageio-ffmpeg, 5 fps like the control rate) and an animated GIF at most
``GIF_MAX_WIDTH`` wide for the report.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from ..constants import CAMERAS, CONTROL_HZ, RGB_KEYS

BANNER_H = 22          # pixels of text banner per line, before nothing else is scaled
GIF_MAX_WIDTH = 640
_FONT = cv2.FONT_HERSHEY_SIMPLEX


def compose_frame(obs: Mapping[str, Any], lines: list[str], scale: int = 2,
                  color: tuple[int, int, int] = (255, 255, 255)) -> np.ndarray:
    """(H * scale + banner, 4 * W * scale, 3) uint8: views left | right | top | wrist and text."""
    views = [np.asarray(obs[RGB_KEYS[c]]) for c in CAMERAS if RGB_KEYS[c] in obs]
    strip = np.concatenate(views, axis=1)
    if scale > 1:
        strip = cv2.resize(strip, (strip.shape[1] * scale, strip.shape[0] * scale), interpolation=cv2.INTER_NEAREST)
    banner = np.zeros((BANNER_H * len(lines), strip.shape[1], 3), np.uint8)
    for i, text in enumerate(lines):
        cv2.putText(banner, text, (6, BANNER_H * i + 16), _FONT, 0.5, color, 1, cv2.LINE_AA)
    return np.ascontiguousarray(np.concatenate([banner, strip], axis=0))


def _pad16(frame: np.ndarray) -> np.ndarray:
    h, w = frame.shape[:2]
    return np.pad(frame, ((0, (-h) % 16), (0, (-w) % 16), (0, 0)))


def write_mp4(path: str | Path, frames: list[np.ndarray], fps: int = CONTROL_HZ) -> Path:
    import imageio.v2 as imageio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.stem + ".tmp" + path.suffix)
    with imageio.get_writer(tmp, fps=fps, codec="libx264", macro_block_size=1, ffmpeg_log_level="error",
                            output_params=["-pix_fmt", "yuv420p"]) as w:
        for f in frames:
            w.append_data(_pad16(f))
    tmp.replace(path)
    return path


def write_gif(path: str | Path, frames: list[np.ndarray], fps: int = CONTROL_HZ,
              max_width: int = GIF_MAX_WIDTH) -> Path:
    import imageio.v2 as imageio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    w = frames[0].shape[1]
    if w > max_width:
        s = max_width / w
        frames = [cv2.resize(f, (max_width, int(round(f.shape[0] * s))), interpolation=cv2.INTER_AREA) for f in frames]
    tmp = path.with_name(path.stem + ".tmp" + path.suffix)
    imageio.mimsave(tmp, frames, format="GIF", duration=1000.0 / fps, loop=0)
    tmp.replace(path)
    return path


class VideoRecorder:
    """Collects the frames of one episode; ``close`` writes ``<stem>.mp4`` and ``<stem>.gif``."""

    def __init__(self, stem: str | Path, title: str, scale: int = 2):
        self.stem, self.title, self.scale = Path(stem), title, scale
        self.frames: list[np.ndarray] = []
        self.paths: list[Path] = []

    def add(self, obs: Mapping[str, Any], instruction: str, completed: int, n_tasks: int) -> None:
        progress = f"  [task {completed + 1}/{n_tasks}]" if n_tasks > 1 else ""
        self.frames.append(compose_frame(obs, [self.title, f'"{instruction}"{progress}  step {len(self.frames)}'],
                                         self.scale))

    def close(self, obs: Mapping[str, Any], instruction: str, completed: int, n_tasks: int, success: bool) -> None:
        verdict = "SUCCESS" if success else (f"FAILED ({completed}/{n_tasks} tasks)" if n_tasks > 1 else "FAILED")
        last = compose_frame(obs, [self.title, f'"{instruction}"  {verdict}'], self.scale,
                             color=(80, 255, 80) if success else (255, 90, 90))
        self.frames.extend([last] * CONTROL_HZ)  # hold the outcome for a second
        self.paths = [write_mp4(self.stem.with_suffix(".mp4"), self.frames),
                      write_gif(self.stem.with_suffix(".gif"), self.frames)]
        self.frames = []
