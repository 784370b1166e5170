"""Writing a stage's files so that the same inputs give the same bytes, and never half a file.

Every JSON file a stage writes goes through ``write_json_atomic``: sorted keys, one layout, a
newline at the end, numpy scalars and arrays as plain numbers, written to a temporary file and
renamed into place (a reader or a kill sees the old file or the new one). ``write_npz`` writes a
numpy archive whose zip entries carry a fixed date (``np.savez`` stamps each with the current
time, so two identical archives differ).

Timings (wall seconds, speeds, dates) are not written into a stage's data: they go to files of
their own that no other stage depends on, ``<results>/timings/<stage>.json`` for the stages whose
outputs live under ``data/`` (``timings_path``).
"""

from __future__ import annotations

import io
import json
import os
import tempfile
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

#: Folder (under the results folder) of the timing files of the stages that write ``data/``.
TIMINGS_DIR = "timings"
#: The date every entry of a ``write_npz`` archive carries (the earliest a zip file can hold).
ZIP_DATE = (1980, 1, 1, 0, 0, 0)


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


def _write_atomic(path: str | os.PathLike, data: bytes) -> Path:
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
    return _write_atomic(path, text.encode())


def write_json_atomic(path: str | os.PathLike, obj: Any) -> Path:
    """``obj`` as ``json_text`` to ``path``, atomically."""
    return write_text_atomic(path, json_text(obj))


def write_npz(path: str | os.PathLike, arrays: Mapping[str, np.ndarray], compress: bool = True) -> Path:
    """``arrays`` as an ``.npz`` archive that ``np.load`` reads, atomically, with entries in the
    given order and a fixed date, so the same arrays always give the same bytes."""
    buf = io.BytesIO()
    method = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
    with zipfile.ZipFile(buf, "w", compression=method) as zf:
        for name, value in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=ZIP_DATE)
            info.compress_type = method
            info.external_attr = 0o644 << 16
            entry = io.BytesIO()
            np.lib.format.write_array(entry, np.asanyarray(value), allow_pickle=False)
            zf.writestr(info, entry.getvalue())
    return _write_atomic(path, buf.getvalue())
