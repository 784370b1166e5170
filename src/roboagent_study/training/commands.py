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
