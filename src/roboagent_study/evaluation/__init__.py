"""The evaluation harness: levels L1-L4, robustness conditions, whole activities, videos.

``config.EvalConfig`` (what to run) -> ``plan`` (episodes and their seeds) -> ``runner.evaluate``
(parallel workers running ``rollout`` episodes) -> ``results`` (``episodes.csv``, one row per
episode) -> ``metrics`` (every aggregate, with Wilson intervals). ``policy_loader`` is the one
place that reads checkpoints; ``stand_ins`` holds the scripted-expert and hold-still policies.
The ``roboagent-study evaluate`` command is in ``commands``.

Import from the sub-modules; this package's import stays light so that the CLI's ``--help`` is fast.
"""
