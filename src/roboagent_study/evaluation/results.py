"""Per-episode result rows: the schema, and ``episodes.csv`` written so that a kill loses nothing.

One row per finished episode (the source of truth; every aggregate is computed from these):

================  ===========================================================================
column            meaning
================  ===========================================================================
method            registered policy name or stand-in (``expert``, ``hold``)
run               the trained run's label (its folder name)
kind              ``task`` or ``activity`` (a whole activity in one episode)
task, skill       the task and its skill (empty for activity rows)
activity          activities the task belongs to, ``;``-joined; the activity for activity rows
level             train / L1 / L2 / L3 / L4
condition         none / blocked_1 / blocked_2 / blocked_3 / perturbed
episode, seed     episode index within (unit, level, condition); its scene seed
success           1 if the task (every task of the activity) succeeded, else 0
steps             control steps taken (5 Hz), over all tasks of an activity
tasks_completed   tasks that succeeded, in order (1 or 0 for task rows)
n_tasks           tasks the episode issues (1 for task rows)
blocked_views     cameras blacked out, ``;``-joined
perturbation      what the perturbation did (empty unless ``perturbed``)
error             the exception of an episode that raised (a failure row), else empty
================  ===========================================================================

The rows are a function of the evaluation's inputs (policy, config, code): a rerun writes the
same ``episodes.csv``, rows in plan order whatever order the workers finished them in. Where the
time went is not in them: a row in memory also carries ``TIMING_COLUMNS``, which the harness
sums into its timing file (``runner.evaluate``'s ``timings``, apart from the results folder):

================  ===========================================================================
wall_s            seconds of worker time (in a lockstep batch: its share of the batch's time)
reset_s           scene layout and settling, rendering excluded
render_s          camera rendering
sim_s             physics and success checks (``env.step`` less rendering)
policy_s          the policy's ``act`` / share of ``act_batch``
================  ===========================================================================

Rows are appended as whole lines as episodes finish (``EpisodeLog``), so a killed run keeps
every finished episode. An episode that raised is a failure row (``error`` set) and also goes to
``errors.csv`` with its traceback; what could not run at all (no env, a dead worker) is only in
``errors.csv``, so a rerun with resume evaluates exactly what is missing.
"""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

#: The columns of ``episodes.csv``: what happened, all of it a rerun with the same seeds reproduces.
EPISODE_COLUMNS = (
    "method", "run", "kind", "task", "skill", "activity", "level", "condition", "episode", "seed",
    "success", "steps", "tasks_completed", "n_tasks", "blocked_views", "perturbation", "error",
)
#: Fields of a row in memory that depend on the machine's speed, not on what happened (never in
#: ``episodes.csv``; an ``episodes.csv`` of older code may hold them, and ``read_rows`` reads them).
TIMING_COLUMNS = ("wall_s", "reset_s", "render_s", "sim_s", "policy_s")
#: Columns a rerun with the same seeds must reproduce exactly.
OUTCOME_COLUMNS = EPISODE_COLUMNS
ERROR_COLUMNS = ("method", "run", "kind", "unit", "level", "condition", "episode", "seed", "error", "traceback")
_INT_COLUMNS = ("episode", "seed", "success", "steps", "tasks_completed", "n_tasks")
_FLOAT_COLUMNS = TIMING_COLUMNS

EPISODES_CSV = "episodes.csv"
ERRORS_CSV = "errors.csv"


def row_key(row: Mapping[str, Any]) -> tuple:
    """What identifies an episode within a results folder (``EpisodeSpec.key`` plus method, run)."""
    unit = row["task"] if row["kind"] == "task" else row["activity"]
    return (row["method"], row["run"], row["kind"], unit, row["level"], row["condition"], int(row["episode"]))


def _parse(row: dict[str, str]) -> dict[str, Any]:
    out: dict[str, Any] = dict(row)
    for c in _INT_COLUMNS:
        if c in out and out[c] != "":
            out[c] = int(out[c])
    for c in _FLOAT_COLUMNS:
        if c in out and out[c] != "":
            out[c] = float(out[c])
    return out


def read_rows(path: str | os.PathLike) -> list[dict[str, Any]]:
    """Rows of an ``episodes.csv`` (or ``errors.csv``), typed; [] when the file does not exist."""
    path = Path(path)
    if not path.is_file():
        return []
    with path.open(newline="") as fh:
        return [_parse(r) for r in csv.DictReader(fh)]


def _csv_text(rows: Iterable[Mapping[str, Any]], columns: tuple[str, ...]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(columns), extrasaction="raise", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({c: r.get(c, "") for c in columns})
    return buf.getvalue()


def write_rows_atomic(path: str | os.PathLike, rows: Iterable[Mapping[str, Any]],
                      columns: tuple[str, ...] = EPISODE_COLUMNS) -> Path:
    """Write every row to ``path`` atomically (``write_text_atomic``): a reader (or a kill) sees
    either the old file or the new one, never half a row."""
    return write_text_atomic(path, _csv_text(rows, columns), newline="")


def write_text_atomic(path: str | os.PathLike, text: str, newline: str | None = None) -> Path:
    """``text`` to ``path`` through a temporary file, synced and renamed into place (never half a file)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", newline=newline) as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _plain(value: Any) -> Any:
    """A numpy scalar as the Python number it holds (JSON knows no numpy)."""
    if hasattr(value, "item"):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable: {value!r}")


def write_json_atomic(path: str | os.PathLike, obj: Any) -> Path:
    """``obj`` as JSON to ``path``, atomically (``write_text_atomic``), in the layout every stage
    writes (``data.files.json_text``: keys sorted, indent 1, a newline at the end), so the same
    object gives the same bytes. (Not imported from ``data``: the ``params`` stage uses this
    module and imports nothing of the data layer.)"""
    return write_text_atomic(path, json.dumps(obj, indent=1, sort_keys=True, default=_plain) + "\n")


def _append_lines(path: Path, rows: list[Mapping[str, Any]], columns: tuple[str, ...]) -> None:
    """Append rows as whole lines in one ``write`` on an O_APPEND descriptor, then fsync: a
    reader sees complete rows, and a kill mid-write leaves at most a partial last line, which
    ``_repair`` drops."""
    text = _csv_text(rows, columns)
    if path.exists() and path.stat().st_size > 0:
        text = text.split("\n", 1)[1]  # the header is there already
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        data = text.encode()
        while data:
            data = data[os.write(fd, data):]
        os.fsync(fd)
    finally:
        os.close(fd)


def _repair(path: Path) -> None:
    """Drop a partial last line (a write cut short by a kill), rewriting the file atomically."""
    if not path.is_file() or path.stat().st_size == 0:
        return
    text = path.read_text()
    if text.endswith("\n"):
        return
    complete = text[: text.rfind("\n") + 1]
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    with os.fdopen(fd, "w", newline="") as fh:
        fh.write(complete)
    os.replace(tmp, path)


class EpisodeLog:
    """``episodes.csv`` of one results folder: the rows already there (resume), plus rows
    appended as episodes finish; ``errors.csv`` beside it holds this call's crashed episodes."""

    def __init__(self, out_dir: str | os.PathLike, resume: bool = True):
        self.out_dir = Path(out_dir)
        self.path = self.out_dir / EPISODES_CSV
        self.errors_path = self.out_dir / ERRORS_CSV
        if not resume and self.path.exists():
            raise ValueError(f"{self.path} exists; resume to add to it, or choose another output folder")
        _repair(self.path)
        self.rows = read_rows(self.path)
        if self.rows and tuple(self.rows[0]) != EPISODE_COLUMNS:
            raise ValueError(f"{self.path} has columns {list(self.rows[0])}, not {list(EPISODE_COLUMNS)}: written "
                             "by other code? Move it away to start over")
        self.new_rows: list[dict[str, Any]] = []
        self.errors: list[dict[str, Any]] = []
        self.errors_path.unlink(missing_ok=True)  # the episodes that failed last time are retried now
        self._keys = {row_key(r) for r in self.rows}

    def done(self, method: str, run: str, spec) -> bool:
        return (method, run, *spec.key) in self._keys

    def append(self, rows: Iterable[Mapping[str, Any]]) -> None:
        rows = [dict(r) for r in rows]
        if not rows:
            return
        for r in rows:
            k = row_key(r)
            if k in self._keys:
                raise ValueError(f"episode {k} is already in {self.path}")
            self._keys.add(k)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        _append_lines(self.path, self._file_rows(rows), EPISODE_COLUMNS)
        self.rows.extend(rows)
        self.new_rows.extend(rows)

    def add_error(self, error: Mapping[str, Any]) -> None:
        self.errors.append(dict(error))
        _append_lines(self.errors_path, [error], ERROR_COLUMNS)

    def sort(self, order: Mapping[tuple, int]) -> None:
        """Rewrite ``episodes.csv`` (and ``errors.csv``) with the rows in ``order`` (row key ->
        place; keys it lacks go last, sorted): parallel workers finish episodes in any order, a
        finished evaluation's file does not depend on it."""
        def place(row: Mapping[str, Any]) -> tuple:
            key = row_key(row)
            return (order.get(key, len(order)), tuple(map(str, key)))

        self.rows = sorted(self.rows, key=place)
        if self.rows:
            write_rows_atomic(self.path, self._file_rows(self.rows))
        if self.errors:
            def error_place(e: Mapping[str, Any]) -> tuple:
                unit = e["unit"]
                key = (e["method"], e["run"], e["kind"], unit, e["level"], e["condition"], int(e["episode"]))
                return (order.get(key, len(order)), tuple(map(str, key)))

            self.errors = sorted(self.errors, key=error_place)
            write_rows_atomic(self.errors_path, self.errors, ERROR_COLUMNS)

    @staticmethod
    def _file_rows(rows: Iterable[Mapping[str, Any]]) -> list[dict[str, Any]]:
        return [{c: r.get(c, "") for c in EPISODE_COLUMNS} for r in rows]
