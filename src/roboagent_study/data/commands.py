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


def _validate_data(args: argparse.Namespace) -> int:
    from roboagent_study.data.validate import validate_path  # lazy: keeps --help fast

    report = validate_path(args.path, known_task_names=args.task_names)
    print(report.summary(max_messages=args.max_messages))
    return 0 if report.ok else 1
