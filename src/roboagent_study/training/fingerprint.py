"""What a stage's result is a function of, recorded so that a persisted output can be trusted.

DVC deletes a stage's outputs before it runs the stage, unless they are ``persist: true``; the
long stages (training, evaluation) persist theirs so that a killed ``dvc repro`` continues
where it stopped. A persisted folder may then hold the work of an earlier setting: DVC re-runs
a stage because its params, its code or its data changed. So each such stage records its
*identity* beside its work and continues only work of the same identity:

- the stage's settings (the run's config, the evaluation's), less what changes only how the work
  is carried out (threads, workers, progress lines);
- its code: the SHA-256 of the project's source files the stage's DVC deps list
  (``code_fingerprint``; ``tests/training/test_fingerprint.py`` checks the lists against
  ``dvc.yaml``);
- its data: every trial file's relative path, size and modification time
  (``files_fingerprint``: a regenerated file gets a new time; hashing gigabytes of images on
  every start would cost more than the short stages it protects), and the SHA-256 of the
  checkpoints it starts from (``file_sha256``: a few megabytes).

Only the standard library.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

PACKAGE = Path(__file__).resolve().parents[1]  # src/roboagent_study

#: The source the train / train_plasticity / finetune stages list (dvc.yaml), relative to the package.
TRAIN_CODE = ("__init__.py", "constants.py", "params.py", "machine.py", "data", "policies", "training")
#: The source the eval stages list.
EVAL_CODE = ("__init__.py", "constants.py", "params.py", "sim", "experts", "data", "policies", "training",
             "evaluation")


def file_sha256(path: str | os.PathLike) -> str:
    """The SHA-256 of a file's bytes (read in 1 MiB blocks)."""
    digest = hashlib.sha256()
    with Path(path).open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def code_fingerprint(parts: Iterable[str] = TRAIN_CODE, root: str | os.PathLike = PACKAGE) -> str:
    """The SHA-256 of the ``.py`` files of ``parts`` (files and folders of the package), by
    relative path and content: a change to any of them changes it."""
    root = Path(root)
    files: list[Path] = []
    for part in parts:
        path = root / part
        if path.is_dir():
            files += sorted(p for p in path.rglob("*.py") if "__pycache__" not in p.parts)
        elif path.is_file():
            files.append(path)
        else:
            raise FileNotFoundError(f"no {part} in {root} (a code fingerprint's part)")
    digest = hashlib.sha256()
    for f in sorted(set(files)):
        digest.update(f.relative_to(root).as_posix().encode() + b"\0")
        digest.update(hashlib.sha256(f.read_bytes()).digest())
    return digest.hexdigest()


def files_fingerprint(roots: Iterable[str | os.PathLike], pattern: str = "*.h5") -> str:
    """A fingerprint of the files matching ``pattern`` under each root (searched recursively; a
    root may be a file): their relative paths, sizes and modification times."""
    digest = hashlib.sha256()
    for i, root in enumerate(roots):
        root = Path(root)
        files = [root] if root.is_file() else sorted(root.rglob(pattern)) if root.is_dir() else []
        if not files:
            digest.update(f"{i}:(none)\n".encode())
        for f in files:
            st = f.stat()
            rel = f.name if f == root else f.relative_to(root).as_posix()
            digest.update(f"{i}:{rel}:{st.st_size}:{st.st_mtime_ns}\n".encode())
    return digest.hexdigest()


def differences(old: Any, new: Any, prefix: str = "") -> list[str]:
    """The dotted keys at which two identities (nested dicts) differ, e.g. ``config.trainer.lr``."""
    if isinstance(old, Mapping) and isinstance(new, Mapping):
        out: list[str] = []
        for k in sorted(set(old) | set(new), key=str):
            key = f"{prefix}.{k}" if prefix else str(k)
            if k not in old or k not in new:
                out.append(key)
            else:
                out += differences(old[k], new[k], key)
        return out
    return [] if old == new else [prefix or "(all)"]
