# The study pipeline. `dvc repro` rebuilds every result from params.yaml; `dvc exp run -S
# scale=smoke` (or any key=value) reruns what a change affects. Data sets and checkpoints go
# to DVC's cache; figures, tables, metrics and the report under results/ are committed.
stages:
  collect:
    cmd: roboagent-study collect
    deps:
      - src/roboagent_study/sim
      - src/roboagent_study/experts
      - src/roboagent_study/data/collect.py
    params:
      - scale
      - seed
      - collect
      - profiles
    outs:
      - data/roboset_sim

  dataset_report:
    cmd: roboagent-study notebook 01_dataset
    deps:
      - data/roboset_sim
      - notebooks/01_dataset.py
      - src/roboagent_study/data/report.py
      - src/roboagent_study/analysis/dataset_figs.py
    params:
      - scale
      - dataset_report
    outs:
      - build/notebooks/01_dataset.ipynb
      - results/dataset:
          cache: false
