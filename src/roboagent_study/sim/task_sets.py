"""The task sets the registry defines: what ``$name`` in a task list may name besides params.yaml's
own ``task_sets`` (``params.expand_task_sets`` splices them in)."""

from __future__ import annotations

from .tasks import ACTIVITIES, tasks_in_split

#: Splits with a set of their own: ``$train`` (the 38 training tasks), ``$L3`` (the held-out
#: tasks), ``$L4`` (the unseen kitchen's). The plasticity task is named on its own.
SPLIT_SETS = ("train", "L3", "L4")


def builtin_task_sets() -> dict[str, list[str]]:
    """``activities`` (every task of the 6 activities, in activity order), each activity by its
    name (``heat_soup``, ...), and each split of ``SPLIT_SETS``."""
    sets = {"activities": list(dict.fromkeys(t for tasks in ACTIVITIES.values() for t in tasks))}
    sets.update({name: list(tasks) for name, tasks in ACTIVITIES.items()})
    sets.update({split: tasks_in_split(split) for split in SPLIT_SETS})
    return sets
