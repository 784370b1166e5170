"""Check a RoboSet file or folder before training on it: layout, shapes, dtypes, NaNs.

Problems are collected, not raised, so one pass lists all of them; every message starts with the
file (and trial) it is about. A NaN final action is the logger's convention, not an error: it is
reported as a warning and the loader drops those steps.
"""

from __future__ import annotations

import os
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from roboagent_study.constants import CAMERAS, CTRL_ARM, CTRL_EE, DEPTH_KEYS, QP_ARM, RGB_KEYS
from roboagent_study.data.roboset import (
    ATTR_AUGMENTED,
    ATTR_TASK,
    DATA_GROUP,
    RECOMMENDED_KEYS,
    VECTOR_SHAPES,
    find_files,
    infer_task_from_path,
    list_trials,
    missing_keys,
)


@dataclass
class Report:
    """What :func:`validate_path` found.

    Attributes:
        path: the file or folder checked.
        files: number of files found; ``files_ok`` of them had no error.
        trials: number of trials read; ``steps`` their logged steps in all.
        tasks: trials per task (task attribute, else inferred from the path).
        image_sizes: trials per camera image size (H, W).
        augmented: number of trials flagged as augmented.
        nan_final_action: trials whose last action(s) are NaN (logger convention; dropped on load).
        errors: problems that make data unusable, each naming its file (and trial).
        warnings: problems the loader handles (NaN final action, missing optional keys).
    """

    path: Path
    files: int = 0
    files_ok: int = 0
    trials: int = 0
    steps: int = 0
    tasks: Counter = field(default_factory=Counter)
    image_sizes: Counter = field(default_factory=Counter)
    augmented: int = 0
    nan_final_action: int = 0
    errors: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when there is no error (warnings allowed)."""
        return not self.errors

    def summary(self, max_messages: int = 20) -> str:
        """A human-readable summary: counts, tasks, image size, then errors and warnings."""
        sizes = ", ".join(f"{h}x{w} ({n})" for (h, w), n in sorted(self.image_sizes.items())) or "-"
        lines = [
            f"RoboSet data at {self.path}",
            f"  files: {self.files} ({self.files_ok} without errors)",
            f"  trials: {self.trials} ({self.augmented} augmented), steps: {self.steps}",
            f"  image size (HxW): {sizes}",
            f"  tasks: {len(self.tasks)}",
        ]
        lines += [f"    {task}: {n} trials" for task, n in sorted(self.tasks.items())]
        for title, msgs in (("errors", self.errors), ("warnings", self.warnings)):
            if msgs:
                lines.append(f"  {title}: {len(msgs)}")
                lines += [f"    {m}" for m in msgs[:max_messages]]
                if len(msgs) > max_messages:
                    lines.append(f"    ... and {len(msgs) - max_messages} more")
        lines.append("  status: " + ("OK" if self.ok else "FAILED"))
        return "\n".join(lines)


def validate_path(
    path: str | os.PathLike,
    *,
    known_task_names: Sequence[str] | None = None,
    verbose: bool = False,
) -> Report:
    """Check every RoboSet file at ``path`` (a ``.h5`` file or a folder searched recursively).

    Per trial: required keys present (missing ones listed by name), shapes agree on the step count
    N and the schema's trailing shapes, images uint8 (N, H, W, 3) of one size, numeric data
    floating point, no NaN except trailing NaN actions, and the first and last image frames
    decompress (catches truncated data). ``known_task_names`` helps infer tasks of files without
    a task attribute. With ``verbose`` the summary is printed. Raises FileNotFoundError only when
    ``path`` does not exist.
    """
    from tqdm import tqdm

    path = Path(path)
    report = Report(path=path)
    files = find_files(path)
    if not files:
        report.errors.append(f"{path}: no .h5 / .hdf5 files found")
    report.files = len(files)
    for file in tqdm(files, desc="validate", unit="file", disable=not verbose or len(files) < 2):
        n_err = len(report.errors)
        _check_file(file, report, known_task_names)
        report.files_ok += len(report.errors) == n_err
    if verbose:
        print(report.summary())
    return report


def _check_file(file: Path, report: Report, known: Sequence[str] | None) -> None:
    try:
        f = h5py.File(file, "r")
    except OSError as err:
        report.errors.append(f"{file}: cannot open as HDF5 (truncated or corrupt?): {err}")
        return
    with f:
        names = list_trials(f)
        if not names:
            report.errors.append(f"{file}: no Trial0..TrialN groups (top-level keys: {list(f.keys())})")
            return
        file_task = f.attrs.get(ATTR_TASK)
        missing_optional: Counter = Counter()
        nan_final = 0
        for name in names:
            where = f"{file}:{name}"
            try:
                nan_final += _check_trial(f[name], where, report, missing_optional)
            except OSError as err:  # data chunks past a truncation point
                report.errors.append(f"{where}: cannot read data (truncated or corrupt?): {err}")
                continue
            task = f[name].attrs.get(ATTR_TASK, file_task)
            if isinstance(task, bytes):
                task = task.decode()
            report.tasks[str(task) if task is not None else infer_task_from_path(file, known)] += 1
            report.augmented += bool(f[name].attrs.get(ATTR_AUGMENTED, f.attrs.get(ATTR_AUGMENTED, False)))
        report.nan_final_action += nan_final
        if nan_final:
            report.warnings.append(
                f"{file}: {nan_final} of {len(names)} trials end in a NaN action "
                "(logger convention; those steps are dropped when loading)"
            )
        for key, n in sorted(missing_optional.items()):
            report.warnings.append(
                f"{file}: {n} of {len(names)} trials lack key {key} (not needed for training)")


def _check_trial(g: h5py.Group, where: str, report: Report, missing_optional: Counter) -> int:
    """Check one trial group; returns 1 if its final action is NaN (handled), else 0."""
    missing = missing_keys(g)
    if missing:
        report.errors.append(f"{where}: missing keys: {', '.join(missing)}")
    for key in RECOMMENDED_KEYS:
        if key not in g:
            missing_optional[key] += 1
    if f"{DATA_GROUP}/{CTRL_ARM}" not in g:
        return 0
    n = g[f"{DATA_GROUP}/{CTRL_ARM}"].shape[0]
    report.trials += 1
    report.steps += n
    n_errors = len(report.errors)

    for key, tail in VECTOR_SHAPES.items():
        if key not in g:
            continue
        ds = g[key]
        ok_shapes = [(n, *tail)] + ([(n, 1)] if tail == () else []) + ([(n,)] if tail == (1,) else [])
        if ds.shape not in ok_shapes:
            report.errors.append(f"{where}: {key} has shape {ds.shape}, expected {(n, *tail)}")
        if ds.dtype.kind != "f":
            report.errors.append(f"{where}: {key} has dtype {ds.dtype}, expected floating point")

    hw = None
    for cam in CAMERAS:
        key = f"{DATA_GROUP}/{RGB_KEYS[cam]}"
        if key not in g:
            continue
        ds = g[key]
        if ds.dtype != np.uint8 or ds.ndim != 4 or ds.shape[0] != n or ds.shape[3] != 3:
            report.errors.append(f"{where}: {key} is {ds.dtype} {ds.shape}, expected uint8 ({n}, H, W, 3)")
            continue
        if hw is not None and ds.shape[1:3] != hw:
            report.errors.append(f"{where}: {key} is {ds.shape[1:3]}, other cameras are {hw}")
        hw = ds.shape[1:3]
        if n:
            ds[0], ds[n - 1]  # decompress the first and last frame: truncation shows up here
        dkey = f"{DATA_GROUP}/{DEPTH_KEYS[cam]}"
        if dkey in g:
            d = g[dkey]
            if d.ndim != 3 or d.shape[0] != n or d.dtype.kind not in "uf":
                report.errors.append(f"{where}: {dkey} is {d.dtype} {d.shape}, expected ({n}, H, W)")
    if hw is not None:
        report.image_sizes[tuple(int(x) for x in hw)] += 1
    if len(report.errors) > n_errors or missing:
        return 0

    # NaN: trailing non-finite actions are the logger's final step; anything else is an error.
    actions = np.concatenate(
        [g[f"{DATA_GROUP}/{CTRL_ARM}"][()], g[f"{DATA_GROUP}/{CTRL_EE}"][()].reshape(n, -1)], axis=1
    )
    qpos = g[f"{DATA_GROUP}/{QP_ARM}"][()]
    bad = ~(np.isfinite(actions).all(axis=1) & np.isfinite(qpos).all(axis=1))
    tail = 0
    while tail < n and bad[n - 1 - tail]:
        tail += 1
    if tail == n:
        report.errors.append(f"{where}: every step has a non-finite action or qpos")
        return 0
    inner = np.flatnonzero(bad[: n - tail])
    if inner.size:
        report.errors.append(
            f"{where}: non-finite action or qpos at steps {inner[:10].tolist()} (not only at the end)"
        )
    checked = {f"{DATA_GROUP}/{k}" for k in (CTRL_ARM, CTRL_EE, QP_ARM)}
    for key in VECTOR_SHAPES:
        if key in g and key not in checked:
            vals = g[key][()]
            if not np.isfinite(vals[: n - tail]).all():  # unused by training: warn only
                report.warnings.append(f"{where}: {key} has non-finite values")
    return int(tail > 0)
