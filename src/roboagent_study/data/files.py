"""Writing a stage's files so that the same inputs give the same bytes, and never half a file.

Every JSON file a stage writes goes through ``write_json_atomic``: sorted keys, one layout, a
newline at the end, numpy scalars and arrays as plain numbers, written to a temporary file and
renamed into place (a reader or a kill sees the old file or the new one).

Timings (wall seconds, speeds, dates) are not written into a stage's data: they go to files of
their own that no other stage depends on, ``<results>/timings/<stage>.json`` for the stages whose
outputs live under ``data/`` (``timings_path``).
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

#: Folder (under the results folder) of the timing files of the stages that write ``data/``.
TIMINGS_DIR = "timings"


def timings_path(stage: str, results_dir: str | os.PathLike = "results") -> Path:
    """``<results_dir>/timings/<stage>.json``: where the stage ``stage`` (of ``dvc.yaml``) records
    its wall time; ``dvc.yaml`` passes the same path to the stage's command."""
    return Path(results_dir) / TIMINGS_DIR / f"{stage}.json"


def _plain(value: Any) -> Any:
    """JSON for what ``json`` does not know: numpy scalars and arrays, paths."""
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    raise TypeError(f"{type(value).__name__} is not JSON serialisable: {value!r}")


def json_text(obj: Any) -> str:
    """``obj`` as the stages write JSON: keys sorted, indent 1, a newline at the end."""
    return json.dumps(obj, indent=1, sort_keys=True, default=_plain) + "\n"


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """``data`` to ``path`` through a temporary file, synced and renamed into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)   # mkstemp makes 0600: the file is an ordinary output
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """``text`` (UTF-8) to ``path`` through a temporary file renamed into place."""
    return write_bytes_atomic(path, text.encode())


def write_json_atomic(path: str | os.PathLike, obj: Any) -> Path:
    """``obj`` as ``json_text`` to ``path``, atomically."""
    return write_text_atomic(path, json_text(obj))
