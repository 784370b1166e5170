# The study pipeline. `dvc repro` rebuilds every result from params.yaml; `dvc exp run -S
# scale=smoke` (or any key=value) reruns what a change affects. Data sets and checkpoints go
# to DVC's cache; figures, tables, metrics and the report under results/ are committed.
plots:
  - results/training/mt_act_metrics.csv:
      x: step
      y: [train_loss, val_loss]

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
      - profiles.smoke.collect
      - profiles.paper.collect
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

  train_mt_act:
    cmd: >-
      roboagent-study train --from-params mt_act --data data/roboset_sim --run-dir runs/mt_act
      && mkdir -p results/training && cp runs/mt_act/metrics.csv results/training/mt_act_metrics.csv
    deps:
      - data/roboset_sim
      - src/roboagent_study/policies
      - src/roboagent_study/training
    params:
      - scale
      - policies.mt_act
      - trainer
      - training_data
      - runs.mt_act
      - profiles.smoke.policies
      - profiles.smoke.trainer
      - profiles.paper.policies
      - profiles.paper.trainer
    outs:
      - runs/mt_act
      - results/training/mt_act_metrics.csv:
          cache: false

  eval_mt_act:
    cmd: >-
      roboagent-study evaluate --checkpoint runs/mt_act --method mt_act --out results/evaluation/mt_act
      --no-resume --quiet
    deps:
      - runs/mt_act
      - src/roboagent_study/evaluation
      - src/roboagent_study/sim
    params:
      - scale
      - evaluation
      - profiles.smoke.evaluation
    outs:
      - results/evaluation/mt_act/episodes.csv:
          cache: false
      - results/evaluation/mt_act/timing.json:
          cache: false
      - results/evaluation/mt_act/eval_config.json:
          cache: false
      - results/evaluation/mt_act/videos:
          cache: false
    metrics:
      - results/evaluation/mt_act/summary.json:
          cache: false
