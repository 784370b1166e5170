"""The `roboagent-study` command: one argument parser, one sub-command per study step.

Each sub-package that offers commands exposes ``add_commands(subparsers)``; the handlers it
registers import their heavy dependencies lazily so that ``--help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys

#: Sub-packages whose ``commands`` module registers sub-commands, in help order.
COMMAND_MODULES = (
    "roboagent_study.sim.commands",
    "roboagent_study.experts.commands",
    "roboagent_study.data.commands",
    "roboagent_study.training.commands",
    "roboagent_study.evaluation.commands",
    "roboagent_study.augment.commands",
    "roboagent_study.notebooks",
    "roboagent_study.stage_params",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="roboagent-study",
        description="Rebuild the RoboAgent (MT-ACT) study in MuJoCo simulation.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as err:
            if err.name == name:  # that step is not built yet
                continue
            raise
        module.add_commands(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.handler(args) or 0)
    except (ValueError, FileNotFoundError, KeyError) as err:
        print(f"roboagent-study {args.command}: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
