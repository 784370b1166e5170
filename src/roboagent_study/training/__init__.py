"""Training: one trainer for every registered policy, checkpoints as plain containers.

Import from the sub-modules (``training.trainer``, ``training.checkpoint``); this package's
import stays light so that the CLI's ``--help`` is fast.
"""
