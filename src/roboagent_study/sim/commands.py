"""Sub-commands about the simulated suite: ``tasks`` and ``expert-check``."""

from __future__ import annotations

import argparse
import json


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("tasks", help="list every task: skill, object, activities, instruction, split")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(handler=_tasks)

    p = subparsers.add_parser("expert-check", help="success of the scripted experts per task (and activity)")
    p.add_argument("--tasks", nargs="*", default=None, metavar="TASK", help="tasks (default: all)")
    p.add_argument("--level", default="L1", help="level for training tasks (held-out tasks use L3 / L4)")
    p.add_argument("--episodes", type=int, default=50, help="episodes per task (default 50)")
    p.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    p.add_argument("--workers", type=int, default=0, help="processes (default: all cores)")
    p.add_argument("--activities", action="store_true", help="also play every activity end to end")
    p.add_argument("--json", action="store_true", help="print JSON (a list of {task, level, episodes, successes})")
    p.set_defaults(handler=_expert_check)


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


def _expert_check(args) -> int:
    from ..experts.check import activity_check, expert_check
    from .tasks import LEVELS

    if args.level not in LEVELS:
        raise ValueError(f"unknown level {args.level!r}; valid: {LEVELS}")
    table = expert_check(args.tasks, args.level, args.episodes, args.seed, args.workers, progress=not args.json)
    acts = activity_check(None, args.level, args.episodes, args.seed, args.workers,
                          progress=not args.json) if args.activities else []
    if args.json:
        rows = [{k: r[k] for k in ("task", "level", "episodes", "successes")} for r in table]
        if acts:
            rows += [{"activity": a["activity"], "level": a["level"], "episodes": a["episodes"],
                      "successes": a["successes"]} for a in acts]
        print(json.dumps(rows, indent=2))
        return 0
    for r in table:
        rate = r["successes"] / r["episodes"]
        print(f"{r['task']:32s} {r['level']:3s} {r['successes']:3d}/{r['episodes']:<3d} {rate:6.1%}"
              + (f"  failed seeds {r['failed_seeds'][:8]}" if r["failed_seeds"] else ""))
    for a in acts:
        print(f"activity {a['activity']:23s} {a['level']:3s} {a['successes']:3d}/{a['episodes']:<3d} "
              f"{a['successes'] / a['episodes']:6.1%}  mean tasks done {a['mean_tasks_completed']:.2f}")
    return 0
