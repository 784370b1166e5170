# The study pipeline. `dvc repro` rebuilds every result from params.yaml; `dvc exp run -S
# scale=smoke` (or any key=value) reruns what a change affects. Data sets and checkpoints go
# to DVC's cache; figures, tables, metrics and the report under results/ are committed.
plots:
  # One line per training run (every run of runs, plasticity_runs, finetune_runs: a test checks),
  # from the curves the train stages write (results/training/<run>_metrics.csv). Validation runs
  # once an epoch (a few points a run here), so the validation plots draw points; the training
  # loss, logged every 50 steps, draws the lines.
  - val_loss_by_step:
      title: Validation loss against optimiser step, one colour per run
      template: scatter
      x: step
      y: &val_loss
        results/training/mt_act_metrics.csv: val_loss
        results/training/mt_act_noaug_metrics.csv: val_loss
        results/training/vil_metrics.csv: val_loss
        results/training/cacti_metrics.csv: val_loss
        results/training/rt1_metrics.csv: val_loss
        results/training/bet_metrics.csv: val_loss
        results/training/abl_base_metrics.csv: val_loss
        results/training/abl_film_off_metrics.csv: val_loss
        results/training/abl_chunk10_metrics.csv: val_loss
        results/training/abl_chunk40_metrics.csv: val_loss
        results/training/abl_aug0_metrics.csv: val_loss
        results/training/abl_aug1_metrics.csv: val_loss
        results/training/sta_flap_open_oven_metrics.csv: val_loss
        results/training/sta_pick_bowl_table_metrics.csv: val_loss
        results/training/sta_slide_in_bowl_metrics.csv: val_loss
        results/training/sta_flap_close_oven_metrics.csv: val_loss
        results/training/heat_soup_multi_metrics.csv: val_loss
        results/training/sta_place_toast_oven_metrics.csv: val_loss
        results/training/mt_act_plastic_metrics.csv: val_loss
  - val_loss_by_samples:
      title: Validation loss against training samples seen, one colour per run
      template: scatter
      x: samples_seen
      x_label: training samples seen (step x batch size)
      y: *val_loss
  - train_loss_by_step:
      title: Training loss against optimiser step, one line per run
      template: linear
      x: step
      y:
        results/training/mt_act_metrics.csv: train_loss
        results/training/mt_act_noaug_metrics.csv: train_loss
        results/training/vil_metrics.csv: train_loss
        results/training/cacti_metrics.csv: train_loss
        results/training/rt1_metrics.csv: train_loss
        results/training/bet_metrics.csv: train_loss
        results/training/abl_base_metrics.csv: train_loss
        results/training/abl_film_off_metrics.csv: train_loss
        results/training/abl_chunk10_metrics.csv: train_loss
        results/training/abl_chunk40_metrics.csv: train_loss
        results/training/abl_aug0_metrics.csv: train_loss
        results/training/abl_aug1_metrics.csv: train_loss
        results/training/sta_flap_open_oven_metrics.csv: train_loss
        results/training/sta_pick_bowl_table_metrics.csv: train_loss
        results/training/sta_slide_in_bowl_metrics.csv: train_loss
        results/training/sta_flap_close_oven_metrics.csv: train_loss
        results/training/heat_soup_multi_metrics.csv: train_loss
        results/training/sta_place_toast_oven_metrics.csv: train_loss
        results/training/mt_act_plastic_metrics.csv: train_loss
  - success_by_training_time:   # the report's table: the universal policy's weights at 4, 10, 16 min
      title: L1 success against training time (minutes)
      template: linear
      x: value
      x_label: training time (minutes)
      y_label: L1 success rate
      y:
        results/tables/training_time.csv: success_rate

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

  augment:                      # the augmented copies of the demonstrations (training data)
    cmd: >-
      roboagent-study augment data/roboset_sim data/augmented --params params.yaml --no-progress
    deps:
      - data/roboset_sim
      - src/roboagent_study/__init__.py
      - src/roboagent_study/constants.py
      - src/roboagent_study/params.py
      - src/roboagent_study/sim
      - src/roboagent_study/data
      - src/roboagent_study/augment
    params:
      - scale
      - augment
      - profiles.smoke.augment
      - profiles.paper.augment
    outs:
      - data/augmented:
          persist: true       # an interrupted run resumes (the folder records its settings and runs)

  augmentation_report:          # mask quality, the augmentation figure, the augment stage's throughput
    cmd: roboagent-study notebook 02_augmentation
    deps:
      - data/augmented        # its files and augment_log.json (the augment stage's runs)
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
      - src/roboagent_study/analysis/dataset_figs.py
    params:
      - scale
      - collect.image_size
      - profiles.smoke.collect
      - profiles.paper.collect
      - augment
      - profiles.smoke.augment
      - profiles.paper.augment
    outs:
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
      - results/augmentation/details.json:   # per camera, per task, the augment stage's record, the config
          cache: false
      - results/augmentation/gallery.npz
    metrics:                    # the headline numbers only (scalars); the rest in details.json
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
        && roboagent-study train-summary ${key} --metrics runs/${key}/metrics.csv --out results/training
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
      metrics:                  # final validation loss, samples seen, steps, wall seconds
        - results/training/${key}_summary.json:
            cache: false

  train_plasticity:
    foreach: ${plasticity_runs}
    do:
      cmd: >-
        roboagent-study train --from-params ${key} --run-dir runs/${key}
        && roboagent-study train-summary ${key} --metrics runs/${key}/metrics.csv --out results/training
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
      metrics:                  # final validation loss, samples seen, steps, wall seconds
        - results/training/${key}_summary.json:
            cache: false

  finetune:
    foreach: ${finetune_runs}
    do:
      cmd: >-
        roboagent-study train --from-params ${key} --run-dir runs/${key}
        && roboagent-study train-summary ${key} --metrics runs/${key}/metrics.csv --out results/training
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
      metrics:                  # final validation loss, samples seen, steps, wall seconds
        - results/training/${key}_summary.json:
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
        - results/evaluation/${key}/tables.json:   # per level, condition, task, activity
            cache: false
        - results/evaluation/${key}/videos
      metrics:                  # success, 95% interval, episodes per level (and condition)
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
      - results/augmentation/details.json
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
