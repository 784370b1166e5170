"""Sub-command ``expert-check``: how often the scripted experts succeed, per task (and activity).

At ``--level train`` (the default) it replays the attempts ``collect`` makes, read from the same
``collect`` section of params.yaml at the same scale (``collect_sessions``): the two cannot
measure different distributions. At L1 / L2 / ... it samples that level's starts.

A command module sits above the layers it drives, as ``cli.py`` does: the train level imports
collect's plan (``data.collect``) lazily, inside the handler.
"""

from __future__ import annotations

import argparse
import json


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "expert-check", help="success of the scripted experts per task (and activity)",
        description="At --level train (default): the experts on collect's own attempts (the same tasks, "
        "scenes and seeds, from params.yaml's `collect` section), judged as collect keeps a demonstration; "
        "--sample N draws N of them per task. At L1 / L2 / L3 / L4: --episodes starts of that level.")
    p.add_argument("--tasks", nargs="*", default=None, metavar="TASK",
                   help="tasks and sets (default: collect's tasks at train, every task otherwise)")
    p.add_argument("--level", default="train",
                   help="train (collect's attempts; default) or L1..L4 (held-out tasks use L3 / L4)")
    p.add_argument("--sample", type=int, default=None, metavar="N",
                   help="train: at most N of collect's attempts per task (default: every attempt collect makes)")
    p.add_argument("--episodes", type=int, default=None, help="L1..L4: episodes per task (default 50)")
    p.add_argument("--seed", type=int, default=None, help="L1..L4: first seed (default 0)")
    p.add_argument("--params", default=None, help="train: params.yaml (default: found upwards from here)")
    p.add_argument("--scale", default=None, help="train: smoke | default | paper (default: params.yaml's)")
    p.add_argument("--section", default=None, metavar="DOTTED",
                   help="train: a params section merged over `collect` (e.g. plasticity.collect)")
    p.add_argument("--workers", type=int, default=0, help="processes (default: all cores)")
    p.add_argument("--activities", action="store_true", help="also play every activity end to end")
    p.add_argument("--json", action="store_true", help="print JSON (a list of one row per task)")
    p.set_defaults(handler=_expert_check)


def collect_config(params_file=None, scale: str | None = None, section: str | None = None, tasks=None):
    """The ``CollectConfig`` that ``roboagent-study collect`` runs with these options."""
    from ..data.collect import CollectConfig
    from ..params import load_params, section_over

    try:   # as data.commands._collect reads it (tests/experts check the two agree)
        params = load_params(params_file, scale)
        values = section_over(params, "collect", section)
        values["seed"] = params.get("seed", 0)
    except FileNotFoundError:
        if params_file:
            raise
        values = {}
    if tasks is not None:
        values["tasks"] = tasks
    return CollectConfig(**values)


def collect_sessions(cfg) -> list:
    """collect's (task, scene) sessions of ``cfg``, each with the seeds it tries, in its order."""
    from ..data.collect import attempt_seeds, plan_units
    from .check import Session

    return [Session(u.task, u.scene, u.n_demos, tuple(attempt_seeds(u, cfg.seed, cfg.max_attempts)))
            for u in plan_units(cfg)]


def _expert_check(args) -> int:
    from ..sim.tasks import LEVELS
    from .check import activity_check, collect_check, expert_check

    if args.level not in LEVELS:
        raise ValueError(f"unknown level {args.level!r}; valid: {LEVELS}")
    if args.level == "train":
        given = [f"--{k}" for k in ("episodes", "seed") if getattr(args, k) is not None]
        if given:
            raise ValueError(f"{' and '.join(given)}: at --level train the check replays collect's own attempts "
                             "(seeds from params.yaml); use --sample N for fewer")
        table = collect_check(collect_sessions(collect_config(args.params, args.scale, args.section, args.tasks)),
                              args.sample, args.workers, progress=not args.json)
    else:
        if args.sample is not None:
            raise ValueError("--sample draws from collect's attempts (--level train); at "
                             f"{args.level} use --episodes N")
        table = expert_check(args.tasks, args.level, args.episodes or 50, args.seed or 0, args.workers,
                             progress=not args.json)
    acts = activity_check(None, args.level, args.episodes or 50, args.seed or 0, args.workers,
                          progress=not args.json) if args.activities else []
    if args.json:
        keys = ("task", "level", "attempts", "successes", "failed", "failure_rate") if args.level == "train" \
            else ("task", "level", "episodes", "successes")
        rows = [{k: r[k] for k in keys} for r in table]
        rows += [{k: a[k] for k in ("activity", "level", "episodes", "successes")} for a in acts]
        print(json.dumps(rows, indent=2))
        return 0
    for r in table:
        n = r["attempts"] if args.level == "train" else r["episodes"]
        failed = r["failed_attempts"] if args.level == "train" else r["failed_seeds"]
        print(f"{r['task']:32s} {r['level']:5s} {r['successes']:3d}/{n:<3d} {r['successes'] / n:6.1%}"
              + (f"  failed {failed[:6]}" if failed else ""))
    for a in acts:
        print(f"activity {a['activity']:23s} {a['level']:5s} {a['successes']:3d}/{a['episodes']:<3d} "
              f"{a['successes'] / a['episodes']:6.1%}  mean tasks done {a['mean_tasks_completed']:.2f}")
    return 0
