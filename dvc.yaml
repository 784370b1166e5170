# The study pipeline. `dvc repro` rebuilds every result from params.yaml; `dvc exp run -S
# scale=smoke` (or any key=value) reruns what a change affects. Data sets and checkpoints go
# to DVC's cache; figures, tables, metrics and the report under results/ are committed.
plots:
  - results/training:           # one CSV per training run: <run>_metrics.csv
      x: step
      y: val_loss

stages:
  collect:
    cmd: roboagent-study collect
    deps:
      - src/roboagent_study/__init__.py
      - src/roboagent_study/constants.py
      - src/roboagent_study/params.py
      - src/roboagent_study/sim
      - src/roboagent_study/experts
      - src/roboagent_study/data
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
      - reference
      - src/roboagent_study/__init__.py
      - src/roboagent_study/constants.py
      - src/roboagent_study/params.py
      - src/roboagent_study/notebooks.py
      - src/roboagent_study/reference.py
      - src/roboagent_study/sim
      - src/roboagent_study/data
      - src/roboagent_study/analysis/__init__.py
      - src/roboagent_study/analysis/dataset_figs.py
    params:
      - scale
      - dataset_report
    outs:
      - build/notebooks/01_dataset.ipynb
      - results/dataset:
          cache: false

  augment:
    cmd: roboagent-study notebook 02_augmentation
    deps:
      - data/roboset_sim
      - notebooks/02_augmentation.py
      - src/roboagent_study/__init__.py
      - src/roboagent_study/constants.py
      - src/roboagent_study/params.py
      - src/roboagent_study/notebooks.py
      - src/roboagent_study/sim
      - src/roboagent_study/experts
      - src/roboagent_study/data
      - src/roboagent_study/augment
      - src/roboagent_study/analysis/__init__.py
      - src/roboagent_study/analysis/augmentation_figs.py
    params:
      - scale
      - augment
      - profiles.smoke.augment
      - profiles.paper.augment
    outs:
      - data/augmented:
          persist: true       # an interrupted run resumes (the folder records its settings)
      - build/notebooks/02_augmentation.ipynb
      - results/augmentation/augmentation.png:
          cache: false
      - results/augmentation/augmentation.pdf:
          cache: false
      - results/augmentation/mask_quality.png:
          cache: false
      - results/augmentation/mask_quality.pdf:
          cache: false
      - results/augmentation/rows.json:
          cache: false
      - results/augmentation/gallery.npz
    metrics:
      - results/augmentation/metrics.json:
          cache: false

  collect_plasticity:           # the held-out new task's demonstrations (plasticity)
    cmd: roboagent-study collect --section plasticity.collect
    deps:
      - src/roboagent_study/__init__.py
      - src/roboagent_study/constants.py
      - src/roboagent_study/params.py
      - src/roboagent_study/sim
      - src/roboagent_study/experts
      - src/roboagent_study/data
    params:
      - scale
      - seed
      - collect
      - plasticity.collect
      - profiles.smoke.collect
      - profiles.smoke.plasticity
      - profiles.paper.collect
    outs:
      - data/plasticity

  augment_plasticity:
    cmd: >-
      roboagent-study augment data/plasticity data/plasticity_aug --params params.yaml
      --section plasticity.augment --no-progress
    deps:
      - data/plasticity
      - src/roboagent_study/__init__.py
      - src/roboagent_study/constants.py
      - src/roboagent_study/params.py
      - src/roboagent_study/sim
      - src/roboagent_study/data
      - src/roboagent_study/augment
    params:
      - scale
      - augment
      - plasticity.augment
      - profiles.smoke.augment
      - profiles.smoke.plasticity
      - profiles.paper.augment
    outs:
      - data/plasticity_aug

  train:
    foreach: ${runs}
    do:
      cmd: >-
        roboagent-study train --from-params ${key} --run-dir runs/${key}
        && mkdir -p results/training && cp runs/${key}/metrics.csv results/training/${key}_metrics.csv
      deps:
        - data/roboset_sim
        - data/augmented
        - src/roboagent_study/__init__.py
        - src/roboagent_study/constants.py
        - src/roboagent_study/params.py
        - src/roboagent_study/data
        - src/roboagent_study/policies
        - src/roboagent_study/training
      params:
        - scale
        - runs.${key}
        - policies.${item.policy}
        - trainer
        - training_data
        - task_sets
        - profiles.smoke.policies
        - profiles.smoke.trainer
        - profiles.smoke.training_data
        - profiles.smoke.task_sets
        - profiles.smoke.runs
        - profiles.paper.policies
        - profiles.paper.trainer
        - budgets
        - profiles.smoke.budgets
        - profiles.paper.budgets
        - profiles.paper.runs
      outs:
        - runs/${key}
        - results/training/${key}_metrics.csv:
            cache: false

  train_plasticity:
    foreach: ${plasticity_runs}
    do:
      cmd: >-
        roboagent-study train --from-params ${key} --run-dir runs/${key}
        && mkdir -p results/training && cp runs/${key}/metrics.csv results/training/${key}_metrics.csv
      deps:
        - data/plasticity
        - data/plasticity_aug
        - src/roboagent_study/__init__.py
        - src/roboagent_study/constants.py
        - src/roboagent_study/params.py
        - src/roboagent_study/data
        - src/roboagent_study/policies
        - src/roboagent_study/training
      params:
        - scale
        - plasticity_runs.${key}
        - policies.${item.policy}
        - trainer
        - training_data
        - profiles.smoke.policies
        - profiles.smoke.trainer
        - profiles.smoke.training_data
        - profiles.paper.policies
        - profiles.paper.trainer
        - budgets
        - profiles.smoke.budgets
        - profiles.paper.budgets
        - profiles.paper.plasticity_runs
      outs:
        - runs/${key}
        - results/training/${key}_metrics.csv:
            cache: false

  finetune:
    foreach: ${finetune_runs}
    do:
      cmd: >-
        roboagent-study train --from-params ${key} --run-dir runs/${key}
        && mkdir -p results/training && cp runs/${key}/metrics.csv results/training/${key}_metrics.csv
      deps:
        - runs/${item.init_from}
        - data/roboset_sim
        - data/augmented
        - data/plasticity
        - data/plasticity_aug
        - src/roboagent_study/__init__.py
        - src/roboagent_study/constants.py
        - src/roboagent_study/params.py
        - src/roboagent_study/data
        - src/roboagent_study/policies
        - src/roboagent_study/training
      params:
        - scale
        - finetune_runs.${key}
        - policies.${item.policy}
        - trainer
        - training_data
        - task_sets
        - profiles.smoke.policies
        - profiles.smoke.trainer
        - profiles.smoke.training_data
        - profiles.smoke.task_sets
        - profiles.smoke.runs
        - profiles.paper.policies
        - profiles.paper.trainer
        - budgets
        - profiles.smoke.budgets
        - profiles.paper.budgets
        - profiles.paper.runs
        - profiles.paper.finetune_runs
      outs:
        - runs/${key}
        - results/training/${key}_metrics.csv:
            cache: false

  eval:
    foreach: ${evals}
    do:
      cmd: roboagent-study evaluate --from-params ${key} --no-resume --quiet
      deps:
        - runs/${item.run}
        - src/roboagent_study/__init__.py
        - src/roboagent_study/constants.py
        - src/roboagent_study/params.py
        - src/roboagent_study/sim
        - src/roboagent_study/experts
        - src/roboagent_study/data
        - src/roboagent_study/policies
        - src/roboagent_study/training
        - src/roboagent_study/evaluation
      params:
        - scale
        - evals.${key}
        - evaluation
        - task_sets
        - profiles.smoke.evaluation
        - profiles.smoke.evals
        - profiles.smoke.task_sets
      outs:
        - results/evaluation/${key}/episodes.csv:
            cache: false
        - results/evaluation/${key}/timing.json:
            cache: false
        - results/evaluation/${key}/eval_config.json:
            cache: false
        - results/evaluation/${key}/videos
      metrics:
        - results/evaluation/${key}/summary.json:
            cache: false

  search:
    foreach: ${searches}
    do:
      cmd: roboagent-study search --from-params ${key} --run-root runs/search_${key} --out results/search
      deps:
        - data/roboset_sim
        - src/roboagent_study/__init__.py
        - src/roboagent_study/constants.py
        - src/roboagent_study/params.py
        - src/roboagent_study/data
        - src/roboagent_study/policies
        - src/roboagent_study/training
      params:
        - scale
        - searches.${key}
        - runs.${item.run}
        - policies
        - trainer
        - training_data
        - task_sets
        - profiles.smoke.searches
        - profiles.smoke.policies
        - profiles.smoke.trainer
        - profiles.smoke.training_data
        - profiles.smoke.task_sets
        - profiles.smoke.runs
        - profiles.paper.policies
        - profiles.paper.trainer
        - budgets
        - profiles.smoke.budgets
        - profiles.paper.budgets
        - profiles.paper.runs
      outs:
        - runs/search_${key}
        - results/search/${key}.csv:
            cache: false
        - results/search/${key}.json:
            cache: false

  audit:                        # does each task need the policy? (hold / random / expert stand-ins)
    cmd: roboagent-study audit --from-params --quiet
    deps:
      - src/roboagent_study/__init__.py
      - src/roboagent_study/constants.py
      - src/roboagent_study/params.py
      - src/roboagent_study/sim
      - src/roboagent_study/experts
      - src/roboagent_study/data
      - src/roboagent_study/policies
      - src/roboagent_study/training
      - src/roboagent_study/evaluation
    params:
      - scale
      - audit
      - profiles.smoke.audit
    outs:
      - results/audit:
          cache: false

  report:
    cmd: roboagent-study notebook 05_report
    deps:
      - results/evaluation
      - results/training
      - results/search
      - results/audit
      - results/augmentation/metrics.json
      - results/dataset
      - data/roboset_sim/collect_summary.json       # the stage-time table reads the collections' logs
      - data/plasticity/collect_summary.json
      - data/plasticity_aug/augment_log.json
      - notebooks/05_report.py
      - reference
      - src/roboagent_study/__init__.py
      - src/roboagent_study/constants.py
      - src/roboagent_study/params.py
      - src/roboagent_study/notebooks.py
      - src/roboagent_study/reference.py
      - src/roboagent_study/sim
      - src/roboagent_study/experts
      - src/roboagent_study/data
      - src/roboagent_study/policies
      - src/roboagent_study/augment
      - src/roboagent_study/training
      - src/roboagent_study/evaluation
      - src/roboagent_study/analysis
    params:
      - scale
      - report
      - policies
      - trainer
      - runs                  # the hyper-parameter table resolves the runs' configs
      - training_data
      - task_sets
      - collect.out
      - augment
      - audit.out
      - profiles.smoke.audit
      - plasticity
      - profiles.smoke.report
      - profiles.smoke.policies
      - profiles.smoke.trainer
      - profiles.smoke.runs
      - profiles.smoke.training_data
      - profiles.smoke.task_sets
      - profiles.smoke.augment
      - profiles.smoke.collect
      - profiles.smoke.plasticity
      - profiles.paper.report
      - profiles.paper.policies
      - profiles.paper.trainer
      - budgets
      - profiles.smoke.budgets
      - profiles.paper.budgets
      - plasticity_runs
      - finetune_runs
      - evals
      - profiles.smoke.evals
      - profiles.paper.plasticity_runs
      - profiles.paper.finetune_runs
      - profiles.paper.runs
      - profiles.paper.augment
      - profiles.paper.collect
    outs:
      - build/notebooks/05_report.ipynb
      - results/figures:
          cache: false
      - results/tables:
          cache: false
      - results/REPORT.md:
          cache: false
      - results/SUMMARY.md:       # the measured figures the README links to (analysis/summary.py)
          cache: false
