"""Running the study's notebooks with papermill (``roboagent-study notebook NAME -p key value``).

Notebooks are kept in git as jupytext percent scripts without outputs (``notebooks/NN_name.py``);
running one converts it to a notebook, executes it with papermill (parameters injected after the
cell tagged ``parameters``) and writes two executed copies:

- ``build/notebooks/NN_name.ipynb``: as executed (a pipeline output, in DVC's cache);
- ``results/notebooks/NN_name.ipynb``: the copy kept in git, which a reader of a fresh clone opens
  (a code host's notebook viewer, ``make lab``): no timings, no path of this machine, and its images
  downsized until it takes at most ``max_notebook_bytes`` (3 MB, and every notebook together 15 MB).

Exploring never destroys. Run by hand (not by DVC) where some of its stage's inputs are missing (a
fresh clone has none of the data sets, runs and recorded rollouts DVC keeps in its cache), a notebook
would rebuild committed results from less than they were built from: the evaluation notebook would
delete the committed GIFs and draw an empty rollout strip. So it runs in a scratch copy of the
repository instead, ``build/scratch/NN_name/`` (``results/`` copied, everything else linked), as it
does with settings of its own (``-p key value``, another ``$ROBOAGENT_SCALE``); its first output says
so and lists why, and the committed files stay as they are (``workdir``). Under DVC (``$DVC_STAGE``
set), run by hand as its stage would be, or outside a DVC project, it runs in place.
"""

from __future__ import annotations

import argparse
import base64
import io
import os
import re
import shutil
import site
import sys
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .params import SCALE_ENV

EXECUTED_DIR = "build/notebooks"
COMMITTED_DIR = "results/notebooks"
SCRATCH_DIR = "build/scratch"
MB = 1_000_000
#: A committed notebook's size cap, and every committed notebook's together (a code host renders them).
MAX_NOTEBOOK_BYTES = 3 * MB
MAX_TOTAL_BYTES = 15 * MB
#: Image widths tried, as a share of each image's own width, until the notebook fits its cap.
IMAGE_SCALES = (1.0, 0.75, 0.5, 0.35, 0.25, 0.18)
IMAGE_TYPES = ("image/png", "image/gif", "image/jpeg")
#: What a scratch copy leaves out: the DVC project (a scratch run is no stage) and git.
SCRATCH_SKIP = (".git", ".dvc", "dvc.yaml", "dvc.lock", "build", "results")
#: The tag of the cell a scratch run opens with.
SCRATCH_TAG = "scratch-note"
#: The top folders under which a machine's paths live (this machine's own are added: ``absolute_path_pattern``).
MACHINE_TOP_FOLDERS = ("home", "root", "work", "tmp", "usr", "opt", "var", "mnt", "srv", "Users", "private")


# --------------------------------------------------------------------------------------
# where a run writes
@dataclass(frozen=True)
class Workdir:
    """Where a notebook runs: ``path`` (the repository, or its scratch copy), the DVC stage that runs
    the notebook, the inputs of that stage missing here, and the settings of this run that the stage's
    own differ from (``parameters`` given, another ``$ROBOAGENT_SCALE``). Either non-empty: ``path`` is
    a scratch copy."""

    path: Path
    stage: str | None = None
    missing: tuple[str, ...] = field(default_factory=tuple)
    changed: tuple[str, ...] = field(default_factory=tuple)

    @property
    def scratch(self) -> bool:
        return bool(self.missing or self.changed)

    def note(self, notebook: str) -> str:
        """The scratch run's first output (Markdown)."""
        why = []
        if self.missing:
            shown = ", ".join(f"`{m}`" for m in self.missing[:8])
            more = f" and {len(self.missing) - 8} more" if len(self.missing) > 8 else ""
            why.append(f"without some of the inputs of its stage `{self.stage}` (missing here: {shown}{more}; "
                       f"DVC keeps them in its cache)")
        if self.changed:
            why.append(f"with settings other than the stage's ({', '.join(f'`{c}`' for c in self.changed)})")
        return (f"**A scratch run.** This notebook ran by hand, {' and '.join(why)}. So that the committed results "
                f"are not rebuilt from other inputs than they were, it ran in a scratch copy of the repository, "
                f"`{SCRATCH_DIR}/{notebook}/`, and wrote every file there: `results/` is left as committed. "
                f"`dvc repro {self.stage}` rebuilds them from the stage's inputs.")


def stage_inputs(notebook: str, root: str | os.PathLike = ".") -> tuple[str | None, list[str]]:
    """The DVC stage whose command runs ``notebook``, and those of its inputs missing at ``root``: a
    dep that is not there, or another stage's output inside a dep folder that is not (the recorded
    rollouts under ``results/evaluation``, which git does not hold). (None, []) outside a DVC project."""
    root = Path(root)
    if not (root / "dvc.yaml").is_file():
        return None, []
    from dvc.repo import Repo

    with Repo(str(root)) as repo:
        stages = list(repo.index.stages)
        runs = [s for s in stages if re.search(rf"roboagent-study notebook {re.escape(notebook)}(\s|$)", s.cmd or "")]
        if len(runs) != 1:
            raise ValueError(f"{len(runs)} stages of {root / 'dvc.yaml'} run notebook {notebook!r}; expected one")
        stage = runs[0]
        deps = [d.def_path for d in stage.deps]
        outs = [o.def_path for s in stages if s is not stage for o in s.outs]
    inside = [o for o in outs if any(o != d and o.startswith(d.rstrip("/") + "/") for d in deps)]
    missing = [p for p in [*deps, *inside] if not (root / p).exists()]
    return stage.addressing, list(dict.fromkeys(missing))


def workdir(notebook: str, root: str | os.PathLike = ".", parameters: dict | None = None) -> Workdir:
    """Where ``notebook`` runs: in place under DVC, outside a DVC project, or run by hand as its stage
    would be (every input at hand, no ``parameters``, no other ``$ROBOAGENT_SCALE``); else in a fresh
    scratch copy of ``root`` (``make_scratch``)."""
    root = Path(root)
    if os.environ.get("DVC_STAGE"):
        return Workdir(root)
    stage, missing = stage_inputs(notebook, root)
    if stage is None:
        return Workdir(root)
    changed = [f"{k}={v!r}" for k, v in (parameters or {}).items()]
    scale = os.environ.get(SCALE_ENV)
    if scale and scale != _recorded_scale(root):
        changed.append(f"${SCALE_ENV}={scale}")
    if not (missing or changed):
        return Workdir(root, stage)
    return Workdir(make_scratch(notebook, root), stage, tuple(missing), tuple(changed))


def _recorded_scale(root: Path) -> str | None:
    import yaml

    params = root / "params.yaml"
    return (yaml.safe_load(params.read_text()) or {}).get("scale", "default") if params.is_file() else None


def kernel_cwd(path: str, root: str | os.PathLike, notebooks_dir: str = "notebooks") -> Path:
    """Where ``make lab`` starts the kernel of the document at ``path`` (relative to ``root``): a study
    notebook (its source ``notebooks/NN_name.py``, or an executed copy ``NN_name.ipynb``) where
    ``workdir`` says, anything else at ``root`` (where the notebooks' relative paths point)."""
    root = Path(root)
    stem = Path(path).name.removesuffix(".py").removesuffix(".ipynb")
    if (root / notebooks_dir / f"{stem}.py").is_file() and Path(path).suffix in (".py", ".ipynb"):
        return workdir(stem, root).path
    return root


def make_scratch(notebook: str, root: str | os.PathLike = ".") -> Path:
    """``<root>/build/scratch/<notebook>/``, made afresh: ``results/`` copied, ``build/params`` and every
    other entry of ``root`` linked (relative links), the DVC project and git left out (``SCRATCH_SKIP``)."""
    root = Path(root)
    scratch = root / SCRATCH_DIR / notebook
    if scratch.exists():
        shutil.rmtree(scratch)
    (scratch / "build").mkdir(parents=True)
    up = Path(*[".."] * len(scratch.relative_to(root).parts))
    for entry in sorted(root.iterdir()):
        if entry.name not in SCRATCH_SKIP:
            (scratch / entry.name).symlink_to(up / entry.name)
    if (root / "build" / "params").exists():
        (scratch / "build" / "params").symlink_to(Path("..") / up / "build" / "params")
    if (root / "results").is_dir():
        shutil.copytree(root / "results", scratch / "results", symlinks=True)
    return scratch


# --------------------------------------------------------------------------------------
# the committed copy
def max_notebook_bytes(count: int) -> int:
    """Each committed notebook's share of the caps, where ``count`` notebooks are committed."""
    if count < 1:
        raise ValueError(f"count must be >= 1, got {count!r}")
    return min(MAX_NOTEBOOK_BYTES, MAX_TOTAL_BYTES // count)


def machine_paths(roots: Iterable[str | os.PathLike] = ()) -> list[tuple[str, str]]:
    """(absolute path, what it reads as) for ``scrub``, longest first: ``roots`` (the repository and
    where the notebook ran) as ``.``, the Python installation, the home folder, the temporary folder."""
    pairs = [(str(Path(r).resolve()), ".") for r in roots]
    pairs += [(p, "<site-packages>") for p in [*site.getsitepackages(), site.getusersitepackages()]]
    pairs += [(sys.prefix, "<python>"), (sys.base_prefix, "<python>"), (str(Path.home()), "~"),
              (tempfile.gettempdir(), "<tmp>")]
    pairs = [(p.rstrip("/"), r) for p, r in pairs if p and p.rstrip("/") not in ("", ".")]
    return sorted(dict(pairs).items(), key=lambda pr: -len(pr[0]))


def _text_fields(nb) -> Iterable[tuple[Any, str]]:
    """(container, key) of every text of the outputs of ``nb`` (images and other binaries left out)."""
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            for key in ("text", "evalue", "traceback"):
                if key in out:
                    yield out, key
            for mime in out.get("data", {}):
                if mime not in IMAGE_TYPES and not mime.startswith("application/pdf"):
                    yield out["data"], mime


def _replace(value, pairs: Sequence[tuple[str, str]]):
    if isinstance(value, list):
        return [_replace(v, pairs) for v in value]
    if isinstance(value, str):
        for path, short in pairs:
            value = value.replace(path, short)
    return value


def scrub(nb, roots: Iterable[str | os.PathLike] = ()) -> None:
    """Drop what depends on the machine or the moment (papermill's and the kernel's timings, the
    temporary paths it ran from) and replace this machine's paths (``machine_paths``) in every output."""
    pairs = machine_paths(roots)
    pm = nb.metadata.get("papermill", {})
    nb.metadata["papermill"] = {k: pm[k] for k in ("parameters",) if k in pm}
    for cell in nb.cells:
        for key in ("papermill", "execution"):
            cell.metadata.pop(key, None)
    for container, key in _text_fields(nb):
        container[key] = _replace(container[key], pairs)


def absolute_path_pattern() -> re.Pattern:
    """An absolute path of a machine in a committed notebook's text (a traceback, a warning, a printed
    path): under one of ``MACHINE_TOP_FOLDERS`` or under the top folder of one of this machine's paths
    (``machine_paths``: the Python installation, the home and temporary folders, the working folder),
    wherever the machine keeps them (a checkout under ``/check`` or ``/builds``)."""
    tops = set(MACHINE_TOP_FOLDERS)
    for path, _ in machine_paths([Path.cwd()]):
        parts = Path(path).parts
        if len(parts) > 1:
            tops.add(parts[1])
    alternatives = "|".join(re.escape(t) for t in sorted(tops))
    return re.compile(rf"(?<![\w.~:/-])/(?:{alternatives})/[\w.-]+")


def absolute_paths(nb) -> list[str]:
    """Every absolute path of a machine (``absolute_path_pattern``) in the outputs of ``nb``, with its cell."""
    pattern = absolute_path_pattern()
    found = []
    for i, cell in enumerate(nb.cells):
        for out in cell.get("outputs", []):
            texts = [out.get(k) for k in ("text", "evalue", "traceback")]
            texts += [v for m, v in out.get("data", {}).items() if m not in IMAGE_TYPES]
            for text in texts:
                text = "\n".join(text) if isinstance(text, list) else text
                if isinstance(text, str):
                    found += [f"cell {i}: {m.group(0)}" for m in pattern.finditer(text)]
    return found


def _resize(data: bytes, mime: str, scale: float) -> bytes:
    """An image (PNG, GIF with every frame, JPEG) at ``scale`` of its width, re-encoded."""
    from PIL import Image, ImageSequence

    img = Image.open(io.BytesIO(data))
    size = (max(1, round(img.width * scale)), max(1, round(img.height * scale)))
    buf = io.BytesIO()
    if mime == "image/gif":
        frames = [f.convert("RGB").resize(size, Image.LANCZOS) for f in ImageSequence.Iterator(img)]
        frames[0].save(buf, format="GIF", save_all=True, append_images=frames[1:], optimize=True,
                       duration=img.info.get("duration", 200), loop=img.info.get("loop", 0))
    elif mime == "image/jpeg":
        img.convert("RGB").resize(size, Image.LANCZOS).save(buf, format="JPEG", quality=85)
    else:
        img.resize(size, Image.LANCZOS).save(buf, format="PNG", optimize=True)
    return buf.getvalue()


def fit_images(nb, max_bytes: int) -> float:
    """Downsize every image output of ``nb`` by the largest ``IMAGE_SCALES`` share at which the notebook
    (as ``nbformat`` writes it) takes at most ``max_bytes``; the share used. ValueError naming the
    smallest size reached if even the smallest share does not fit."""
    import nbformat

    images = [(out["data"], mime, base64.b64decode("".join(out["data"][mime])))
              for cell in nb.cells for out in cell.get("outputs", []) for mime in IMAGE_TYPES
              if mime in out.get("data", {})]
    size = len(nbformat.writes(nb).encode())
    for scale in IMAGE_SCALES:
        if scale < 1:
            for data, mime, raw in images:
                data[mime] = base64.b64encode(_resize(raw, mime, scale)).decode()
            size = len(nbformat.writes(nb).encode())
        if size <= max_bytes:
            return scale
        if not images:
            break
    raise ValueError(f"the executed notebook takes {size} bytes with its {len(images)} images at "
                     f"{IMAGE_SCALES[-1]:g} of their width, over its cap of {max_bytes} bytes")


def committed_copy(executed: str | os.PathLike, dest: str | os.PathLike, max_bytes: int,
                   roots: Iterable[str | os.PathLike] = ()) -> Path:
    """The executed notebook ``executed`` written to ``dest`` as git keeps it: ``scrub``-bed, its
    images fitted to ``max_bytes`` (``fit_images``), atomically. ValueError if an output still holds
    an absolute path of the machine (nothing is written)."""
    import nbformat

    nb = nbformat.read(str(executed), as_version=4)
    scrub(nb, roots)
    left = absolute_paths(nb)
    if left:
        raise ValueError(f"{executed}: outputs hold absolute paths of this machine, not written to {dest}: "
                         f"{left[:5]}")
    fit_images(nb, max_bytes)
    dest = Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = dest.with_name(f".{dest.name}.tmp")
    tmp.write_text(nbformat.writes(nb))
    os.replace(tmp, dest)
    return dest


# --------------------------------------------------------------------------------------
# running
def _note_cell(text: str):
    import nbformat

    cell = nbformat.v4.new_code_cell(f"# {SCRATCH_TAG}: added by roboagent_study.notebooks for a run by hand\n"
                                     f"from IPython.display import Markdown\nMarkdown({text!r})")
    cell.metadata["tags"] = [SCRATCH_TAG]
    return cell


def run_notebook(name: str, parameters: dict | None = None, notebooks_dir: str = "notebooks",
                 root: str | os.PathLike = ".", kernel: str = "python3") -> Path:
    """Execute notebook ``name`` (``notebooks_dir/<name>.py`` under ``root``) where ``workdir`` says,
    writing its executed copy to ``EXECUTED_DIR`` and its committed copy to ``COMMITTED_DIR`` there;
    the executed copy's path."""
    import jupytext
    import papermill

    root = Path(root)
    stem = name.removesuffix(".py")
    src = root / notebooks_dir / f"{stem}.py"
    if not src.exists():
        available = sorted(p.stem for p in (root / notebooks_dir).glob("*.py"))
        raise FileNotFoundError(f"no notebook {src}; available: {available}")
    where = workdir(stem, root, parameters)
    out = where.path / EXECUTED_DIR
    out.mkdir(parents=True, exist_ok=True)
    nb = jupytext.read(src)
    nb.metadata["kernelspec"] = {"name": kernel, "display_name": "Python 3", "language": "python"}
    if where.scratch:
        nb.cells.insert(0, _note_cell(where.note(stem)))
        print(f"{stem}: a scratch run in {where.path} ({', '.join([*where.missing, *where.changed])})",
              file=sys.stderr)
    source = out / f".{stem}.source.ipynb"
    jupytext.write(nb, source)
    executed = out / f"{stem}.ipynb"
    tmp = out / f".{stem}.running.ipynb"
    try:
        papermill.execute_notebook(str(source), str(tmp), parameters=parameters or {}, kernel_name=kernel,
                                   cwd=str(where.path), progress_bar=False)
        count = max(1, len(list((root / notebooks_dir).glob("*.py"))))
        committed_copy(tmp, where.path / COMMITTED_DIR / f"{stem}.ipynb", max_notebook_bytes(count),
                       roots=[root, where.path])
        os.replace(tmp, executed)
    finally:
        source.unlink(missing_ok=True)
        tmp.unlink(missing_ok=True)
    return executed


def _parse_value(text: str):
    import yaml

    return yaml.safe_load(text)


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("notebook", help="execute a study notebook with papermill")
    p.add_argument("name", help="notebook name, e.g. 01_dataset")
    p.add_argument("-p", "--parameter", nargs=2, action="append", default=[], metavar=("KEY", "VALUE"),
                   help="notebook parameter (value parsed as YAML)")
    p.set_defaults(handler=_notebook)


def _notebook(args) -> int:
    params = {k: _parse_value(v) for k, v in args.parameter}
    print(run_notebook(args.name, params))
    return 0
