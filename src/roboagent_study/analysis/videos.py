"""The few rollout GIFs kept in git (``results/videos``): chosen from an evaluation's recorded
episodes (``results/evaluation/<eval>/videos/<level>/*.gif``), a few per level, and written
under a total size cap, downsized (narrower, fewer frames) until they fit.

The cap is checked on the files as written: if even the smallest version does not fit, nothing
is left behind and the error says by how much.
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ..constants import CONTROL_HZ
from ..evaluation.video import write_gif

MB = 1_000_000
#: Widths tried, widest first, and every k-th frame kept; the first (width, k) that fits is kept.
WIDTHS = (640, 480, 360, 256, 192)
STRIDES = (1, 2, 3)


def read_gif(path: str | os.PathLike) -> list[np.ndarray]:
    """The frames of a GIF as (H, W, 3) uint8 arrays."""
    import imageio.v2 as imageio

    return [np.asarray(f)[..., :3] for f in imageio.mimread(str(path), memtest=False)]


#: A kept GIF's name: ``<level>_<task or activity>_<condition>_ep<episode>.gif`` (``evaluation.runner``'s
#: ``<level>/<unit>_<condition>_ep<episode>`` with the level folder prefixed).
KEPT_NAME = re.compile(
    r"^(?P<level>[^_]+)_(?P<unit>.+)_(?P<condition>none|blocked_\d+|perturbed)_ep(?P<episode>\d+)\.gif$")


def rollout_success(rows: pd.DataFrame, eval_name: str, gif_name: str) -> bool | None:
    """Whether the episode a kept GIF shows succeeded, from the eval's rows; None if not found."""
    m = KEPT_NAME.match(gif_name)
    if m is None or rows.empty:
        return None
    r = rows[(rows["eval"] == eval_name) & (rows["level"] == m["level"]) & (rows["condition"] == m["condition"])
             & (rows["episode"].astype(int) == int(m["episode"]))
             & ((rows["task"] == m["unit"]) | (rows["activity"] == m["unit"]))]
    return bool(int(r["success"].iloc[0])) if len(r) == 1 else None


def choose_videos(video_dir: str | os.PathLike, per_level: int) -> list[Path]:
    """Up to ``per_level`` GIFs of each level folder of ``video_dir`` (sorted names), levels in order."""
    if per_level < 0:
        raise ValueError(f"per_level must be >= 0, got {per_level!r}")
    root = Path(video_dir)
    levels = sorted(p for p in root.iterdir() if p.is_dir()) if root.is_dir() else []
    return [g for lv in levels for g in sorted(lv.glob("*.gif"))[:per_level]]


def keep_videos(sources: Sequence[str | os.PathLike], out_dir: str | os.PathLike, max_bytes: int,
                names: Sequence[str] | None = None) -> list[Path]:
    """Write each GIF of ``sources`` into ``out_dir`` (as ``names``, default the sources' level and
    name) so that all of them together take at most ``max_bytes``: every GIF gets an equal share
    and is written at the widest ``WIDTHS`` and smallest ``STRIDES`` that fit it. GIFs already in
    ``out_dir`` that are not written now are removed. ValueError if one cannot fit its share."""
    if max_bytes <= 0:
        raise ValueError(f"max_bytes must be positive, got {max_bytes!r}")
    sources = [Path(s) for s in sources]
    names = list(names) if names is not None else [f"{s.parent.name}_{s.name}" for s in sources]
    if len(names) != len(sources) or len(set(names)) != len(names):
        raise ValueError(f"need one distinct name per source: {len(sources)} sources, names {names}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    share = max_bytes // max(1, len(sources))
    written: list[Path] = []
    try:
        for src, name in zip(sources, names):
            written.append(_fit(read_gif(src), out / name, share, src))
    except ValueError:
        for p in written:
            p.unlink(missing_ok=True)
        raise
    for stale in set(out.glob("*.gif")) - set(written):
        stale.unlink()
    return written  # each fits its share of max_bytes, so together they fit it


def _candidates(width: int) -> list[tuple[int, int]]:
    """(width, stride) pairs, largest first: the source's width (at most ``WIDTHS[0]``), then each
    narrower width of ``WIDTHS``, at every stride."""
    first = min(width, WIDTHS[0])
    widths = [first, *(w for w in WIDTHS if w < first)]
    return sorted(((w, k) for k in STRIDES for w in widths), key=lambda c: c[0] ** 2 / c[1], reverse=True)


def _fit(frames: list[np.ndarray], path: Path, budget: int, src: Path) -> Path:
    """Write ``frames`` at the largest candidate that fits ``budget`` bytes. After the first try,
    sizes are estimated (pixels x frames) to skip candidates that cannot fit; each is still
    checked on the file written."""
    tmp = path.with_name(f".{path.stem}.fit.gif")
    cands = _candidates(frames[0].shape[1])
    first_size, smallest, i = None, None, 0
    try:
        while i < len(cands):
            width, stride = cands[i]
            write_gif(tmp, frames[::stride], fps=max(1, CONTROL_HZ // stride), max_width=width)
            size = tmp.stat().st_size
            smallest = size if smallest is None else min(smallest, size)
            if size <= budget:
                os.replace(tmp, path)
                return path
            if first_size is None:   # jump to the first candidate estimated to fit
                first_size = size
                w0, k0 = cands[0]
                est = [first_size * (w / w0) ** 2 * k0 / k for w, k in cands]
                i = next((j for j, e in enumerate(est) if j > 0 and e <= budget), i + 1)
            else:
                i += 1
    finally:
        tmp.unlink(missing_ok=True)
    w_min, k_max = cands[-1]
    raise ValueError(f"{src}: even at width {w_min} and every {k_max}th frame the GIF takes "
                     f"{smallest} bytes, over its share {budget} of the size cap")
