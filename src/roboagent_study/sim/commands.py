"""Sub-command about the simulated suite: ``tasks`` (``expert-check`` is the experts': ``experts.commands``)."""

from __future__ import annotations

import argparse
import json


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("tasks", help="list every task: skill, object, activities, instruction, split")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(handler=_tasks)


def _tasks(args) -> int:
    from .tasks import TASKS

    rows = [{"task": t.name, "skill": t.skill, "object": t.obj, "activities": list(t.activities),
             "instruction": t.instruction, "split": t.split, "horizon": t.horizon} for t in TASKS.values()]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(f"{'task':30s} {'skill':11s} {'object':10s} {'split':10s} {'activities':30s} instruction")
    for r in rows:
        print(f"{r['task']:30s} {r['skill']:11s} {r['object']:10s} {r['split']:10s} "
              f"{','.join(r['activities']) or '-':30s} {r['instruction']}")
    return 0
