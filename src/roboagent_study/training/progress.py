"""Where a long stage is, as one plain line every few seconds (no bar).

A stage run by ``dvc repro`` writes to a terminal or, under ``make repro | tee``, to a file: a
tqdm bar redraws itself ten times a second, which a log file keeps as thousands of lines. A
``ProgressLine`` prints the first update, then at most one line every ``every_s`` seconds, and
the last one, e.g.::

    train mt_act: 12,000/60,000 samples (20%), loss 0.312, 95 samples/s, ~8 min left
    evaluate mt_act: 120/690 episodes (17%), 104 episodes/min, ~5 min left

to stderr and, where given, appended to a log file (the same lines). Only the standard library.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TextIO

#: Seconds between two progress lines (the first and the last always print).
DEFAULT_EVERY_S = 15.0


def format_duration(seconds: float) -> str:
    """``~40 s``, ``~8 min``, ``~2.5 h``: a remaining time, as rough as an estimate is."""
    if seconds < 90:
        return f"~{max(1, round(seconds))} s"
    if seconds < 90 * 60:
        return f"~{round(seconds / 60)} min"
    return f"~{seconds / 3600:.1f} h"


class ProgressLine:
    """Progress of ``total`` units of work (samples, episodes), one line at a time.

    label: what is running (``train mt_act``).  unit: the unit's plural (``samples``).
    every_s: seconds between lines.  enabled: False prints nothing (``update`` still counts).
    log_path: a file the same lines are appended to (the stage's log).  rate: ``"s"`` gives the
    speed per second (``95 samples/s``), ``"min"`` per minute (``104 episodes/min``).
    """

    def __init__(self, label: str, total: int, unit: str, *, every_s: float = DEFAULT_EVERY_S,
                 enabled: bool = True, stream: TextIO | None = None, log_path: str | os.PathLike | None = None,
                 rate: str = "s", clock: Callable[[], float] = time.monotonic):
        if every_s <= 0:
            raise ValueError(f"every_s must be > 0 seconds, got {every_s}")
        if rate not in ("s", "min"):
            raise ValueError(f"rate must be 's' or 'min', got {rate!r}")
        self.label, self.total, self.unit, self.every_s = label, int(total), unit, float(every_s)
        self.enabled, self.stream, self.rate, self.clock = enabled, stream, rate, clock
        self.log_path = None if log_path is None else Path(log_path)
        self._t0 = clock()
        self._start_done: int | None = None  # units done when this call began (a resumed run's start)
        self._last: float | None = None
        self.lines: list[str] = []

    def line(self, done: int, extra: str = "", left_s: float | None = None, finished: bool = False) -> str:
        """The text of a progress line at ``done`` units (``extra``: e.g. ``loss 0.312``).
        ``left_s``: the time left where the caller knows better (a time budget), else estimated
        from this call's speed; ``finished``: the last line, which says ``done``."""
        parts = [f"{self.label}: {done:,}/{self.total:,} {self.unit}"
                 + (f" ({100 * done / self.total:.0f}%)" if self.total else "")]
        if extra:
            parts.append(extra)
        elapsed = self.clock() - self._t0
        start = self._start_done if self._start_done is not None else done
        speed = (done - start) / elapsed if elapsed > 0 else 0.0
        if speed > 0:
            parts.append(f"{speed:,.1f} {self.unit}/s" if self.rate == "s" else f"{speed * 60:,.1f} {self.unit}/min")
            estimate = max(0, self.total - done) / speed
            left_s = estimate if left_s is None else min(left_s, estimate)
        if finished:
            parts.append("done")
        elif left_s is not None:
            parts.append(f"{format_duration(left_s)} left")
        return ", ".join(parts)

    def start(self, done: int = 0) -> None:
        """Mark the units already done when this call begins (a resumed run), so the speed
        counts this call's work only."""
        self._t0, self._start_done = self.clock(), int(done)

    def update(self, done: int, extra: str = "", left_s: float | None = None) -> bool:
        """Print a line if one is due (the first update, then ``every_s`` after the last one);
        returns whether it printed."""
        if self._start_done is None:
            self._start_done = 0
        now = self.clock()
        if self._last is not None and now - self._last < self.every_s:
            return False
        self._last = now
        self._emit(self.line(done, extra, left_s))
        return True

    def close(self, done: int, extra: str = "") -> None:
        """The last line (always printed): where the work ended, and ``done``."""
        if self._start_done is None:
            self._start_done = done
        self._emit(self.line(done, extra, finished=True))

    def _emit(self, text: str) -> None:
        self.lines.append(text)
        if not self.enabled:
            return
        print(text, file=self.stream or sys.stderr, flush=True)
        if self.log_path is not None:
            with self.log_path.open("a") as fh:
                fh.write(text + "\n")
