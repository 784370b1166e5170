"""Is every result the report reads of one generation? DVC's own records say.

The report reads rows that many stages wrote, often in different sittings. A row is of the current
generation when the stage that wrote it, and every stage upstream of that one, recorded the data,
code and params the repository holds now. Two checks, neither needs DVC's cache:

- ``dvc status`` of every stage upstream of the report: a stage whose recorded deps, params or outs
  differ from the current ones (code edited, a param changed, rows rewritten by hand) is stale. A path
  DVC calls ``deleted`` (an output not checked out on this machine) is not a change of generation; the
  second check covers it.
- the lock's chain: each dep that another stage makes must carry the hash that stage's ``dvc.lock``
  entry records for it (an evaluation of an earlier run, a run on earlier data).

An evaluation folder that no stage of ``dvc.yaml`` writes is an orphan: rows of an eval since removed.

The report (notebook 07) refuses or marks a mixed set (``report.generations``); the notebooks 03-06
always mark: their tables label a stale eval's rows "(stale)" (``ReportConfig.stale``) and their
figures hatch its bars (``study_figs``) and dash a stale run's training curves (``stale_runs``).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

#: What ``report.generations`` may be: refuse a mixed report, or mark every stale row in it.
MODES = ("refuse", "mark")
#: The stages that train a run (``<stage>@<run>``).
TRAIN_STAGES = ("train", "train_plasticity", "finetune")


@dataclass(frozen=True)
class Generations:
    """The stale stages (stage -> why), the orphan eval folders, and the eval stages each reads."""

    stale: dict[str, list[str]] = field(default_factory=dict)
    orphans: list[str] = field(default_factory=list)
    upstream: dict[str, set[str]] = field(default_factory=dict)   # eval key -> stages it rests on
    run_upstream: dict[str, set[str]] = field(default_factory=dict)   # run -> its train stage and those it rests on
    checked: bool = True          # False: no DVC project here (a notebook run outside the pipeline)
    n_upstream: int = 0           # stages checked

    def summary(self) -> str:
        """One line for the notebook: the banner when mixed or unchecked, else what was checked."""
        return self.markdown() or (f"**One generation:** all {self.n_upstream} stages upstream of the report are "
                                   f"up to date (`dvc status` and the lock's chain), and each of the "
                                   f"{len(self.upstream)} evaluation folders is written by its stage.")

    @property
    def mixed(self) -> bool:
        return bool(self.stale or self.orphans)

    def stale_evals(self) -> dict[str, list[str]]:
        """eval key -> the stale stages its rows rest on (itself included); orphans too."""
        out = {key: sorted(s for s in {f"eval@{key}", *ups} if s in self.stale)
               for key, ups in self.upstream.items()}
        out = {key: stages for key, stages in out.items() if stages}
        out.update({key: ["no stage of dvc.yaml writes it"] for key in self.orphans})
        return dict(sorted(out.items()))

    def stale_runs(self) -> dict[str, list[str]]:
        """run -> the stale stages its training rests on (its train stage included)."""
        out = {run: sorted(s for s in ups if s in self.stale) for run, ups in self.run_upstream.items()}
        return dict(sorted((run, stages) for run, stages in out.items() if stages))

    def markdown(self) -> str:
        """The banner REPORT.md opens with when the results are mixed ('' when they are not)."""
        if not self.checked:
            return ("> **Generations not checked:** these results were not read inside a DVC project, so "
                    "nothing shows that they are one generation.\n")
        if not self.mixed:
            return ""
        lines = ["> **MIXED GENERATIONS: this report is not one generation of results.** The stages below "
                 "recorded data, code or params other than the current ones (`dvc status`), so their rows "
                 "are from an earlier generation; every row of an evaluation listed here is marked "
                 "**(stale)** in the tables. `dvc repro` re-runs them.", ">"]
        lines += [f"> - `{stage}`: {'; '.join(why)}" for stage, why in sorted(self.stale.items())]
        lines += [f"> - `results/evaluation/{key}`: no stage of dvc.yaml writes it" for key in self.orphans]
        return "\n".join(lines) + "\n"


def _reasons(entries: Iterable[Any]) -> list[str]:
    """``dvc status`` entries of one stage -> the changes that are a change of generation."""
    why = []
    for entry in entries:
        if isinstance(entry, str):           # e.g. "changed command", "always changed"
            why.append(entry)
            continue
        for kind, changes in entry.items():  # "changed deps" / "changed outs": path -> state
            for path, state in changes.items():
                if isinstance(state, Mapping):   # params.yaml: key -> state
                    why += [f"param {key} {st}" for key, st in state.items()]
                elif state != "deleted":
                    why.append(f"{kind.removeprefix('changed ')} {path} {state}")
    return why


def lock_chain(lock: Mapping[str, Any], stages: Iterable[str] | None = None) -> dict[str, list[str]]:
    """Stages (of ``stages``, default all) one of whose deps another stage makes with another hash."""
    entries = lock.get("stages", {}) or {}
    made = {o["path"]: (name, o.get("md5")) for name, st in entries.items() for o in st.get("outs", []) or []}
    wanted = set(entries) if stages is None else set(stages)
    stale: dict[str, list[str]] = {}
    for name in sorted(wanted & set(entries)):
        for dep in entries[name].get("deps", []) or []:
            maker = made.get(dep["path"])
            if maker and maker[1] != dep.get("md5"):
                stale.setdefault(name, []).append(f"its {dep['path']} is not {maker[0]}'s current output")
    return stale


def check(root: str | os.PathLike = ".", stage: str = "report",
          evaluation_dir: str | os.PathLike = "results/evaluation") -> Generations:
    """The generations of everything upstream of ``stage`` in the DVC project at ``root``.

    ``stage`` itself is left out: while DVC runs it, it is the one being brought up to date.
    """
    import networkx as nx
    from dvc.repo import Repo

    root = Path(root)
    if not (root / "dvc.yaml").is_file():
        return Generations(checked=False)
    with contextlib.chdir(root), Repo(".") as repo:   # stage addresses are relative to the cwd
        stages = {s.addressing: s for s in repo.index.stages}
        if stage not in stages:
            raise ValueError(f"no stage {stage!r} in {root / 'dvc.yaml'}; stages: {sorted(stages)}")
        graph = repo.index.graph
        upstream_stages = sorted(nx.descendants(graph, stages[stage]), key=lambda s: s.addressing)
        upstream = [s.addressing for s in upstream_stages]
        status: dict[str, Any] = {}
        with repo.lock:   # each stage's own status: `repo.status(targets)` re-collects per target (~1 s each)
            for st in upstream_stages:
                status.update(st.status())
        evals = {name.split("@", 1)[1]: {s.addressing for s in nx.descendants(graph, st)}
                 for name, st in stages.items() if name.startswith("eval@")}
        runs = {name.split("@", 1)[1]: {name, *(s.addressing for s in nx.descendants(graph, st))}
                for name, st in stages.items() if name.split("@", 1)[0] in TRAIN_STAGES and "@" in name}
    stale = {name: why for name, entries in status.items() if (why := _reasons(entries))}
    lock_file = root / "dvc.lock"
    lock = yaml.safe_load(lock_file.read_text()) if lock_file.is_file() else {}
    for name, why in lock_chain(lock or {}, upstream).items():
        stale.setdefault(name, []).extend(why)
    eval_root = root / evaluation_dir
    folders = sorted(p.name for p in eval_root.iterdir() if p.is_dir()) if eval_root.is_dir() else []
    orphans = [key for key in folders if key not in evals]
    return Generations(stale=dict(sorted(stale.items())), orphans=orphans,
                       upstream={key: ups for key, ups in evals.items() if key in folders},
                       run_upstream={run: ups for run, ups in runs.items()   # the runs the stage reads
                                     if any(f"{t}@{run}" in upstream for t in TRAIN_STAGES)},
                       n_upstream=len(upstream))


def mark(config, stage: str, root: str | os.PathLike = ".") -> tuple[Any, Generations]:
    """For the notebooks 03-06: ``config`` (a ``ReportConfig``) with the stale evals of everything
    upstream of ``stage`` set (whatever ``report.generations`` says: refusing is the report's
    call, these notebooks always mark), and the check itself (its banner, its ``stale_runs``)."""
    import dataclasses

    gens = check(root, stage=stage, evaluation_dir=Path(config.out) / "evaluation")
    return dataclasses.replace(config, stale=tuple(gens.stale_evals())), gens


def enforce(generations: Generations, mode: str) -> dict[str, list[str]]:
    """``refuse``: raise, listing the stale evaluations; ``mark``: the stale evals to mark."""
    if mode not in MODES:
        raise ValueError(f"report.generations must be one of {MODES}, got {mode!r}")
    stale = generations.stale_evals()
    if generations.mixed and mode == "refuse":
        listed = "\n".join(f"  {key}: {', '.join(why)}" for key, why in stale.items()) or "  (none)"
        others = "\n".join(f"  {s}: {'; '.join(w)}" for s, w in generations.stale.items()
                           if not s.startswith("eval@"))
        raise RuntimeError("the results are not one generation; stale evaluations:\n" + listed
                           + ("\nstale stages upstream:\n" + others if others else "")
                           + "\nRe-run them (`dvc repro`), or set report.generations: mark for an interim "
                             "report that marks every stale row.")
    return stale
