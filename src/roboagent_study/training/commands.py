"""The ``roboagent-study train`` sub-command (heavy imports happen only when it runs)."""

from __future__ import annotations

import argparse


def _train(args: argparse.Namespace) -> int:
    from roboagent_study.training.train import run_from_args

    return run_from_args(args)


def add_commands(subparsers) -> None:
    from roboagent_study.training.train import add_train_arguments

    parser = subparsers.add_parser(
        "train",
        help="train a policy (MT-ACT or a baseline) from a config file",
        description="Train a registered policy. The config file has policy / trainer / data "
        "sections; runs under torchrun for data parallelism "
        "(torchrun --nproc_per_node N -m roboagent_study.training.train ...).",
    )
    add_train_arguments(parser)
    parser.set_defaults(handler=_train)
    add_search_command(subparsers)
    add_summary_command(subparsers)


def _search(args: argparse.Namespace) -> int:
    from roboagent_study.params import load_params
    from roboagent_study.training.search import (
        grid_search,
        search_config_from_params,
        search_summary,
        write_search_outputs,
    )

    params = load_params(args.params, args.scale)
    config, grid, used = search_config_from_params(params, args.from_params)
    result = grid_search(config, grid, args.run_root)
    summary = search_summary(args.from_params, config, grid, result, used)
    table, path = write_search_outputs(args.out, args.from_params, result, summary)
    best = ", ".join(f"{k} = {v}" for k, v in summary["best"].items())
    print(f"search {args.from_params}: {len(result.rows)} points; lowest validation loss "
          f"{summary['best_val_loss']:.4f} at {best}; the run uses "
          f"{'the same' if summary['used_is_best'] else summary['used']} -> {table}, {path}")
    return 0


def add_search_command(subparsers) -> None:
    parser = subparsers.add_parser(
        "search",
        help="grid-search a baseline's hyper-parameters by validation loss (the paper's grids)",
        description="Train one short run per grid point of a search of params.yaml's `searches` "
        "section and keep the point with the lowest validation loss. Interrupted searches resume; "
        "finished points are not trained again.",
    )
    parser.add_argument("--from-params", required=True, metavar="NAME", help="a search of params.yaml's `searches`")
    parser.add_argument("--params", default=None, help="params.yaml (default: found upwards)")
    parser.add_argument("--scale", default=None, help="scale (default: params.yaml's)")
    parser.add_argument("--run-root", required=True, help="folder for the grid's runs (one sub-folder each)")
    parser.add_argument("--out", default="results/search", help="folder for <name>.csv and <name>.json")
    parser.set_defaults(handler=_search)


def _train_summary(args: argparse.Namespace) -> int:
    import json
    from pathlib import Path

    from roboagent_study.training.summary import batch_size_of, write_run_results
    from roboagent_study.training.train import RUN_CONFIG

    if not Path(args.metrics).is_file():
        raise FileNotFoundError(f"no training log at {args.metrics}: expected a run's metrics.csv")
    run_config = Path(args.metrics).with_name(RUN_CONFIG)
    record = json.loads(run_config.read_text()) if run_config.is_file() else {}  # the run's own record
    if "batch_size" in record:  # the trainer's resolved batch (no torch import: a stage's ~4 s)
        batch_size = int(record["batch_size"])
    elif "config" in record:
        batch_size = batch_size_of(record["config"])
    else:
        from roboagent_study.params import load_params
        from roboagent_study.training.train import config_from_params

        batch_size = batch_size_of(config_from_params(load_params(args.params, args.scale), args.run))
    paths = write_run_results(args.run, args.metrics, args.out, batch_size, record, timings_dir=args.timings,
                              timings_out=args.timings_out)
    print(f"{args.run}: {', '.join(map(str, paths))}")
    return 0


def add_summary_command(subparsers) -> None:
    parser = subparsers.add_parser(
        "train-summary",
        help="a run's training curve (with samples seen) and final metrics for results/training",
        description="Write <out>/<RUN>_metrics.csv (the run's metrics.csv with a samples_seen column), "
        "<out>/<RUN>_summary.json (final validation loss and samples seen: the run's DVC metrics), "
        "<out>/<RUN>_run.json (the machine, threads and precision, samples / steps / frame-epochs / "
        "trajectory-epochs, the snapshots), all functions of the run, and the run's times (wall seconds, "
        "samples/s, each snapshot's wall time) to <out>/../timings/train_<RUN>.json, which no stage depends on. "
        "The batch size comes from run_config.json beside --metrics, else from params.yaml.",
    )
    parser.add_argument("run", metavar="RUN", help="the run's name (a run of params.yaml for the batch size)")
    parser.add_argument("--metrics", required=True, help="the run's training log (runs/<RUN>/metrics.csv)")
    parser.add_argument("--out", default="results/training", help="folder for <RUN>_metrics.csv, <RUN>_summary.json")
    parser.add_argument("--timings", default=None, metavar="DIR",
                        help="the run's timings folder (train --timings; default: beside --metrics)")
    parser.add_argument("--timings-out", default=None, metavar="FILE",
                        help="where the run's times go (default: <out>/../timings/train_<RUN>.json)")
    parser.add_argument("--params", default=None, help="params.yaml (default: found upwards)")
    parser.add_argument("--scale", default=None, help="scale (default: params.yaml's)")
    parser.set_defaults(handler=_train_summary)
