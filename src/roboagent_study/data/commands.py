"""Sub-commands of the data layer: ``roboagent-study validate-data PATH``."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    """Register the data sub-commands on the CLI's sub-parsers."""
    p = subparsers.add_parser(
        "validate-data",
        help="check RoboSet .h5 files (layout, shapes, dtypes, NaNs) and summarise them",
        description="Check a RoboSet .h5 file, or every one under a folder, and print a summary: "
        "files, trials, steps, tasks, image size, errors and warnings. Exits 1 on any error.",
    )
    p.add_argument("path", type=Path, help="a .h5 file or a folder searched recursively")
    p.add_argument("--task-names", nargs="*", default=None, metavar="NAME",
                   help="known task names, to recognise the task of files without attributes")
    p.add_argument("--max-messages", type=int, default=20, help="errors / warnings listed (default 20)")
    p.set_defaults(handler=_validate_data)

    p = subparsers.add_parser(
        "collect",
        help="record scripted demonstrations in the RoboSet layout (sizes from params.yaml)",
        description="Run the scripted experts over the training tasks and scenes and write RoboSet "
        ".h5 files. Defaults come from the `collect` section of params.yaml (at its `scale`); "
        "options override them. Resumable: files that exist are skipped.",
    )
    p.add_argument("--params", default=None, help="params.yaml (default: found upwards from here)")
    p.add_argument("--scale", default=None, help="smoke | default | paper (default: params.yaml's)")
    p.add_argument("--section", default=None, metavar="DOTTED",
                   help="a params section merged over `collect` (e.g. plasticity.collect)")
    p.add_argument("--out", default=None, help="dataset root folder")
    p.add_argument("--tasks", nargs="*", default=None, metavar="TASK", help="tasks and sets, e.g. '$train' (quoted: the shell expands $)")
    p.add_argument("--demos-per-task", type=int, default=None)
    p.add_argument("--scenes", nargs="*", type=int, default=None)
    p.add_argument("--workers", type=int, default=None, help="processes (0 = all cores)")
    p.add_argument("--no-depth", action="store_true", help="do not record depth images")
    p.add_argument("--timings", default=None, metavar="JSON",
                   help="write this call's wall time and counts here (kept out of the dataset folder, "
                        "whose files depend on the settings alone)")
    p.set_defaults(handler=_collect)


def _validate_data(args: argparse.Namespace) -> int:
    from roboagent_study.data.validate import validate_path  # lazy: keeps --help fast

    report = validate_path(args.path, known_task_names=args.task_names)
    print(report.summary(max_messages=args.max_messages))
    return 0 if report.ok else 1


def _collect(args: argparse.Namespace) -> int:
    import json

    from roboagent_study.data.collect import CollectConfig, collect
    from roboagent_study.params import load_params, section_over

    try:
        params = load_params(args.params, args.scale)
        section = section_over(params, "collect", args.section)
        section["seed"] = params.get("seed", 0)
    except FileNotFoundError:
        if args.params:
            raise
        section = {}
    for key in ("out", "tasks", "scenes", "workers"):
        if getattr(args, key) is not None:
            section[key] = getattr(args, key)
    if args.demos_per_task is not None:
        section["demos_per_task"] = args.demos_per_task
    if args.no_depth:
        section["depth"] = False
    summary = collect(CollectConfig(**section), timings=args.timings)
    brief = {k: v for k, v in summary.items() if k not in ("config", "per_task")}
    print(json.dumps(brief, indent=2))
    failed = {t: d for t, d in summary["per_task"].items() if d["failed"]}
    if failed:
        print("tasks with failed (discarded) demonstrations:", json.dumps(failed))
    return 0
