"""Data layer: the RoboSet HDF5 schema and its I/O, validation, instruction embeddings, and the
action-chunk dataset.

Modules (imported directly; this package imports nothing heavy so the CLI stays fast):

- ``roboset``: schema constants, :class:`TrialData`, ``write_trials`` / ``read_trial`` /
  ``iter_trials``, ``trial_path`` and ``infer_task_from_path``.
- ``validate``: ``validate_path(path) -> Report``.
- ``language``: ``InstructionEncoder`` (all-MiniLM-L6-v2, offline, cached).
- ``dataset``: ``RoboSetDataset``, ``DatasetConfig``, ``NormStats``, ``make_datasets``.
- ``commands``: the ``validate-data`` sub-command.
"""
