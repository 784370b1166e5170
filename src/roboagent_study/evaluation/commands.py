"""The ``roboagent-study evaluate`` and ``audit`` sub-commands (heavy imports happen only when
they run).

::

    roboagent-study evaluate --checkpoint runs/mt_act_s0 --level L1 L2 --episodes 10
    roboagent-study evaluate --method expert --level L1 --tasks slide_open_drawer --episodes 3
    roboagent-study evaluate --checkpoint runs/mt_act_s0 --level L1 --conditions none blocked_1 perturbed
    roboagent-study evaluate --checkpoint runs/mt_act_s0 --level L1 --activities all

    roboagent-study audit --levels L1 L2 --hold-episodes 2 --random-episodes 10 --check

Rows go to ``results/evaluation/<run>/episodes.csv`` (``--out`` to change); a rerun resumes.
Where the time went goes to ``--timings`` (default ``<out>/timing.json``; for ``--from-params NAME``,
``results/timings/eval_<NAME>.json``, apart from the rows, which are a function of the inputs).
The audit's rows go to ``<out>/<method>/episodes.csv`` and its table to ``--table``.
Options left out come from the ``evaluation`` section of ``--params`` (default ``params.yaml``
when it exists), then from ``EvalConfig``'s defaults.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

DEFAULT_OUT_ROOT = Path("results") / "evaluation"
#: Where the study's training runs live (``runs/<run>``, the DVC train stages' outputs).
RUNS_ROOT = Path("runs")
#: The instruction embeddings the training runs cache (``training_data.cache_dir``); rollouts reuse them.
EMBEDDING_CACHE = Path("data") / "cache" / "instruction_embeddings.json"


def add_evaluate_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--from-params", metavar="EVAL", default=None,
                        help="an evaluation of params.yaml's `evals` section: its run (runs/<run>), method and "
                             "options over the `evaluation` section; rows go to results/evaluation/<EVAL>")
    parser.add_argument("--checkpoint", default=None,
                        help="checkpoint file or training run folder (best.pt, else last.pt)")
    parser.add_argument("--method", default=None,
                        help="policy name to expect in the checkpoint, or a stand-in without one: expert, hold, random")
    parser.add_argument("--level", "--levels", dest="levels", nargs="+", default=None,
                        help="generalization level(s): L1 L2 L3 L4 (train for a sanity check)")
    parser.add_argument("--episodes", type=int, default=None, help="episodes per task and level")
    parser.add_argument("--tasks", nargs="+", default=None,
                        help="task names and sets, e.g. '$L3' (default: every task of each level)")
    parser.add_argument("--activities", nargs="+", default=None,
                        help="whole activities to run (names, or 'all'); at L1 / L2 only")
    parser.add_argument("--activity-episodes", type=int, default=None, help="episodes per activity and level")
    parser.add_argument("--conditions", nargs="+", default=None,
                        help="none blocked_1 blocked_2 blocked_3 perturbed (default: none)")
    parser.add_argument("--workers", type=int, default=None, help="rollout processes (0 = all cores, 1 = in-process)")
    parser.add_argument("--envs-per-worker", type=int, default=None,
                        help="envs stepped in lockstep per batched policy call")
    parser.add_argument("--image-size", type=int, nargs=2, metavar=("H", "W"), default=None,
                        help="camera image size (default: the policy's image_hw, else the env default)")
    parser.add_argument("--horizon", type=int, default=None, help="steps per task (default: each task's own)")
    parser.add_argument("--device", default=None, help="policy device: cpu, cuda, auto")
    parser.add_argument("--videos", type=int, default=None, dest="videos_per_level", help="videos per level")
    parser.add_argument("--out", default=None, help="results folder (default results/evaluation/<run>)")
    parser.add_argument("--run-name", default=None, help="the run's label in rows (default: its folder name)")
    parser.add_argument("--timings", default=None, metavar="FILE",
                        help="where this call's times go (JSON; default: <out>/timing.json, for --from-params "
                             "NAME results/timings/eval_NAME.json), apart from the rows")
    parser.add_argument("--params", default="params.yaml", help="params file with an `evaluation` section")
    again = parser.add_mutually_exclusive_group()
    again.add_argument("--no-resume", action="store_true",
                       help="refuse to write into a folder that already holds episodes.csv")
    again.add_argument("--continue", dest="continue_eval", action="store_true",
                       help="what a DVC stage does: resume the rows in the folder if they are of this checkpoint, "
                            "config and code; a folder holding rows of anything else is emptied, with a message, "
                            "and the evaluation starts over")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    parser.add_argument("--embedding-cache", default=str(EMBEDDING_CACHE),
                        help="instruction embeddings computed earlier (a memo: a sentence found there skips "
                             "loading the sentence model, ~10 s; one missing is embedded and added); "
                             f"'none': keep them in memory only (default: {EMBEDDING_CACHE})")


def build_run(args: argparse.Namespace):
    """(config, policy source, out folder) from parsed arguments; every check happens here."""
    from .config import EvalConfig
    from .policy_loader import policy_spec

    params_source = args.params
    if args.from_params:
        params_source = _apply_eval_spec(args)
    config = EvalConfig.from_params(
        params_source, levels=args.levels, episodes=args.episodes, tasks=args.tasks, activities=args.activities,
        activity_episodes=args.activity_episodes, conditions=args.conditions, workers=args.workers,
        envs_per_worker=args.envs_per_worker, image_size=args.image_size, horizon=args.horizon,
        device=args.device, videos_per_level=args.videos_per_level, resume=False if args.no_resume else None)
    source, info = policy_spec(args.method, args.checkpoint, config.device, args.run_name)
    hw = info.get("image_hw")
    if hw is not None:
        if config.image_size is not None and tuple(config.image_size) != tuple(hw):
            raise ValueError(f"--image-size {list(config.image_size)} differs from the policy's image_hw {list(hw)}")
        config.image_size = tuple(hw)
    out = Path(args.out) if args.out else DEFAULT_OUT_ROOT / source.run
    return config, source, out


def _apply_eval_spec(args: argparse.Namespace) -> dict:
    """Fill ``args`` from ``evals.<args.from_params>`` of the params file; returns the evaluation
    section (``evaluation`` with the eval's own options merged over it). Command-line options win."""
    from ..params import load_params
    from .config import expand_tasks

    if not Path(args.params).is_file():
        raise FileNotFoundError(f"--from-params needs a params file; none at {args.params}")
    params = load_params(args.params)
    evals = dict(params.get("evals") or {})
    if args.from_params not in evals:
        raise ValueError(f"unknown evaluation {args.from_params!r}; evals in {args.params}: {sorted(evals)}")
    spec = dict(evals[args.from_params] or {})
    run, method, file = spec.pop("run", None), spec.pop("method", None), spec.pop("checkpoint", None)
    if run is None and method is None:
        raise ValueError(f"evals.{args.from_params} needs a `run` (a training run) or a stand-in `method`")
    if args.checkpoint is None and run is not None:  # the run's best, or a file of it (a snapshot)
        args.checkpoint = str(RUNS_ROOT / run / file) if file else str(RUNS_ROOT / run)
    args.method = args.method or method
    args.run_name = args.run_name or run
    args.out = args.out or str(DEFAULT_OUT_ROOT / args.from_params)
    if getattr(args, "timings", None) is None:
        from ..data.files import timings_path

        args.timings = str(timings_path(f"eval_{args.from_params}"))
    sets, name = params.get("task_sets"), f"evals.{args.from_params}"
    if "tasks" in spec:
        spec["tasks"] = expand_tasks(spec["tasks"], f"{name}.tasks", sets)
    if spec.get("tasks_by_level"):
        spec["tasks_by_level"] = {lv: expand_tasks(v, f"{name}.tasks_by_level.{lv}", sets)
                                  for lv, v in spec["tasks_by_level"].items()}
    return {**dict(params.get("evaluation") or {}), **spec}


def _evaluate(args: argparse.Namespace) -> int:
    from .metrics import level_table
    from .runner import evaluate

    config, source, out = build_run(args)
    try:
        cache = None if args.embedding_cache in (None, "none") else args.embedding_cache
        result = evaluate(config, source, out, embedding_cache=cache, progress=not args.quiet,
                          log=lambda m: print(m, file=sys.stderr),
                          restart_changed=getattr(args, "continue_eval", False),
                          timings=getattr(args, "timings", None))
    except RuntimeError as err:
        print(f"roboagent-study evaluate: error: {err}", file=sys.stderr)
        return 1
    table = level_table(result.rows)
    if not table.empty:
        print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    t = result.timing
    if result.new_rows:
        print(f"{len(result.new_rows)} episodes in {t['elapsed_s']:.1f} s: {t['episodes_per_min']:.1f} episodes/min "
              f"(render {t['render_share']:.0%}, sim {t['sim_share']:.0%}, policy {t['policy_share']:.0%}, "
              f"reset {t['reset_share']:.0%}); {result.skipped} resumed; rows in {out / 'episodes.csv'}")
    for e in result.errors:
        print(f"FAILED {e['kind']} {e['unit']} level {e['level']} condition {e['condition']} episode "
              f"{e['episode']} seed {e['seed']}: {e['error']}", file=sys.stderr)
    return 1 if result.errors else 0


DEFAULT_AUDIT_OUT = Path("results") / "audit"


def _audit_from_params(args: argparse.Namespace) -> dict:
    """The ``audit`` section of the params file (the DVC stage's settings), profile merged."""
    from ..params import load_params
    from .config import expand_tasks

    if not Path(args.params).is_file():
        raise FileNotFoundError(f"--from-params needs a params file; none at {args.params}")
    params = load_params(args.params)
    section = dict(params.get("audit") or {})
    if not section:
        raise ValueError(f"{args.params} has no `audit` section")
    if section.get("tasks") is not None:  # params.yaml's task sets too ($ablation, ...)
        section["tasks"] = expand_tasks(section["tasks"], "audit.tasks", params.get("task_sets"))
    known = {"out", "table", "methods", "levels", "tasks", "episodes", "skill_episodes", "horizon", "workers"}
    bad = sorted(set(section) - known)
    if bad:
        raise ValueError(f"unknown key(s) {bad} in {args.params}'s audit section; valid: {sorted(known)}")
    return section


def _audit(args: argparse.Namespace) -> int:
    from .audit import DEFAULT_EPISODES, AuditConfig, failing, run_audit

    spec = _audit_from_params(args) if args.from_params else {}
    episodes = spec.get("episodes") or {}
    if not isinstance(episodes, dict):
        episodes = {m: episodes for m in DEFAULT_EPISODES}
    episodes = {m: getattr(args, f"{m}_episodes") or args.episodes or episodes.get(m, n)
                for m, n in DEFAULT_EPISODES.items()}
    levels = args.levels or spec.get("levels")
    kw = {"levels": levels} if levels else {}
    config = AuditConfig(methods=tuple(args.methods or spec.get("methods") or DEFAULT_EPISODES),
                         episodes=episodes, skill_episodes=spec.get("skill_episodes") or {},
                         tasks=args.tasks or spec.get("tasks"),
                         horizon=args.horizon if args.horizon is not None else spec.get("horizon"),
                         workers=args.workers if args.workers is not None else spec.get("workers", 1), **kw)
    out = Path(args.out or spec.get("out") or DEFAULT_AUDIT_OUT)
    args.table = args.table or spec.get("table")
    try:
        table = run_audit(config, out, table_path=args.table, progress=not args.quiet,
                          log=lambda m: print(m, file=sys.stderr), timings_dir=args.timings)
    except RuntimeError as err:
        print(f"roboagent-study audit: error: {err}", file=sys.stderr)
        return 1
    bad = failing(table)
    print(table.to_string(index=False, float_format=lambda v: f"{v:.2f}"))
    print(f"{len(table)} task-levels audited; {len(bad)} solved without the policy"
          + (": " + ", ".join(f"{r.task}@{r.level}" for r in bad.itertuples()) if len(bad) else ""))
    return 1 if args.check and len(bad) else 0


def add_audit_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--from-params", action="store_true",
                        help="take the settings from the params file's `audit` section (options given win)")
    parser.add_argument("--params", default="params.yaml", help="params file with an `audit` section")
    parser.add_argument("--methods", nargs="+", default=None,
                        help="stand-ins to roll out: hold random expert (default: all three)")
    parser.add_argument("--level", "--levels", dest="levels", nargs="+", default=None,
                        help="levels to audit (default: train L1 L2 L3 L4); each task at those it is valid for")
    parser.add_argument("--tasks", nargs="+", default=None, help="task names (default: every task)")
    parser.add_argument("--episodes", type=int, default=None, help="episodes per task and level, every method")
    for m, n in (("hold", 2), ("random", 10), ("expert", 5)):
        parser.add_argument(f"--{m}-episodes", type=int, default=None,
                            help=f"episodes per task and level of {m} (default {n}; overrides --episodes)")
    parser.add_argument("--horizon", type=int, default=None, help="steps per task (default: each task's own)")
    parser.add_argument("--workers", type=int, default=None, help="rollout processes (0 = all cores; default 1)")
    parser.add_argument("--out", default=None, help=f"folder of the rows, one per method (default {DEFAULT_AUDIT_OUT})")
    parser.add_argument("--table", default=None, help="CSV of the per-task-and-level table (default <out>/audit.csv)")
    parser.add_argument("--timings", default=None, metavar="DIR",
                        help="folder for each method folder's times (<DIR>/<folder>.json), apart from the rows "
                             "(default: timing.json in each folder)")
    parser.add_argument("--check", action="store_true",
                        help="exit 1 when hold succeeds on a task or random on 5%% or more of its episodes")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def add_commands(subparsers) -> None:
    parser = subparsers.add_parser(
        "evaluate",
        help="evaluate a trained policy (or a stand-in) at generalization levels L1-L4",
        description="Roll out a policy in the kitchen at the requested levels, robustness conditions and "
                    "activities, in parallel workers; per-episode rows, summary, timing and videos go to "
                    "results/evaluation/<run>/.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_evaluate_arguments(parser)
    parser.set_defaults(handler=_evaluate)
    audit = subparsers.add_parser(
        "audit",
        help="the task audit: hold / random / expert stand-ins on every task at every level",
        description="Roll out the hold, random and expert stand-ins on every task at every level it is valid "
                    "for: a task the hold or random stand-in solves does not need the policy.",
    )
    add_audit_arguments(audit)
    audit.set_defaults(handler=_audit)
    add_summary_command(subparsers)


def _eval_summary(args: argparse.Namespace) -> int:
    from .results import EPISODES_CSV
    from .summary import rewrite_summaries

    missing = [f for f in args.folders if not (Path(f) / EPISODES_CSV).is_file()]
    if missing:  # before writing any
        raise FileNotFoundError(f"no {EPISODES_CSV} in {missing}: expected evaluations' results folders "
                                "(results/evaluation/<name>)")
    for folder in args.folders:
        metrics, tables = rewrite_summaries(folder)
        print(f"{folder}: {metrics.name}, {tables.name}")
    return 0


def add_summary_command(subparsers) -> None:
    parser = subparsers.add_parser(
        "eval-summary",
        help="rewrite evaluations' summary.json (DVC metrics) and tables.json from their episodes.csv",
        description="Recompute each results folder's summary.json (the success rate per level, and per "
                    "condition where there are several) and tables.json (their 95%% Wilson intervals and "
                    "episodes; per task, per activity) from the per-episode rows already there.",
    )
    parser.add_argument("folders", nargs="+", metavar="FOLDER", help="results folders, e.g. results/evaluation/*")
    parser.set_defaults(handler=_eval_summary)
