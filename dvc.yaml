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
  params:                       # what each stage reads of params.yaml, resolved at the scale (stage_params.py)
    cmd: roboagent-study stage-params --out build/params
    deps:
      - src/roboagent_study/__init__.py
      - src/roboagent_study/params.py
      - src/roboagent_study/stage_params.py
      - src/roboagent_study/evaluation/__init__.py
      - src/roboagent_study/evaluation/results.py
      - params.yaml             # all of it, as a file (its values are not copied into dvc.lock, which DVC
                                # rewrites after every stage); every other stage depends on its file below
    outs:
      - build/params

  collect:                      # the data depend on the params alone; the call's wall time goes to results/timings
    cmd: roboagent-study collect --timings results/timings/collect.json
    deps:
      - build/params/collect.json
      - src/roboagent_study/__init__.py
      - src/roboagent_study/constants.py
      - src/roboagent_study/params.py
      - src/roboagent_study/sim
      - src/roboagent_study/experts
      - src/roboagent_study/data
    outs:
      - data/roboset_sim
      - results/timings/collect.json:   # wall time, demonstrations per minute (read by the report; no stage's
          cache: false                  # dep; not a DVC metric: times would crowd dvc exp show)

  dataset_report:
    cmd: roboagent-study notebook 01_dataset
    deps:
      - build/params/dataset_report.json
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
      - src/roboagent_study/analysis/dataset_captions.py
      - src/roboagent_study/analysis/dataset_figs.py
      - src/roboagent_study/analysis/figures.py
    outs:
      - build/notebooks/01_dataset.ipynb
      - results/notebooks/01_dataset.ipynb:   # the executed copy kept in git (figures inline, at most 3 MB)
          cache: false
      - results/dataset:
          cache: false

  augment:                      # the augmented copies of the demonstrations (training data)
    cmd: >-
      roboagent-study augment data/roboset_sim data/augmented --params params.yaml --no-progress
      --timings results/timings/augment.json
    deps:
      - build/params/augment.json
      - data/roboset_sim
      - src/roboagent_study/__init__.py
      - src/roboagent_study/constants.py
      - src/roboagent_study/params.py
      - src/roboagent_study/sim
      - src/roboagent_study/data
      - src/roboagent_study/augment
    outs:
      - data/augmented:
          persist: true       # an interrupted run resumes (the folder records the settings that painted it)
      - results/timings/augment.json:   # one entry per run (a resumed run adds one); no stage's dep
          cache: false
          persist: true

  augmentation_report:          # mask quality, the augmentation figure, the augment stage's throughput
    cmd: roboagent-study notebook 02_augmentation
    deps:
      - build/params/augmentation_report.json
      - data/augmented        # its files (the augment stage's run log, results/timings/augment.json, is read
                              # for the throughput shown and written to timing.json, not a dep: times only)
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
      - src/roboagent_study/analysis/figures.py
    outs:
      - build/notebooks/02_augmentation.ipynb
      - results/notebooks/02_augmentation.ipynb:   # the executed copy kept in git (figures inline, at most 3 MB)
          cache: false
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
      - results/augmentation/timing.json:    # speeds and times (the stage's and the augment stage's); no stage's dep
          cache: false
    metrics:                    # the headline numbers only (scalars); the rest in details.json
      - results/augmentation/metrics.json:
          cache: false

  collect_plasticity:           # the held-out new task's demonstrations (plasticity)
    cmd: roboagent-study collect --section plasticity.collect --timings results/timings/collect_plasticity.json
    deps:
      - build/params/collect_plasticity.json
      - src/roboagent_study/__init__.py
      - src/roboagent_study/constants.py
      - src/roboagent_study/params.py
      - src/roboagent_study/sim
      - src/roboagent_study/experts
      - src/roboagent_study/data
    outs:
      - data/plasticity
      - results/timings/collect_plasticity.json:
          cache: false

  augment_plasticity:
    cmd: >-
      roboagent-study augment data/plasticity data/plasticity_aug --params params.yaml
      --section plasticity.augment --no-progress --timings results/timings/augment_plasticity.json
    deps:
      - build/params/augment_plasticity.json
      - data/plasticity
      - src/roboagent_study/__init__.py
      - src/roboagent_study/constants.py
      - src/roboagent_study/params.py
      - src/roboagent_study/sim
      - src/roboagent_study/data
      - src/roboagent_study/augment
    outs:
      - data/plasticity_aug
      - results/timings/augment_plasticity.json:
          cache: false

  train:
    foreach: ${runs}
    do:
      cmd: >-
        roboagent-study train --from-params ${key} --run-dir runs/${key} --timings runs/timings/${key} --continue
        && roboagent-study train-summary ${key} --metrics runs/${key}/metrics.csv --timings runs/timings/${key}
        --out results/training
      deps:
        - build/params/train/${key}.json
        - data/roboset_sim
        - data/augmented
        - src/roboagent_study/__init__.py
        - src/roboagent_study/constants.py
        - src/roboagent_study/params.py
        - src/roboagent_study/machine.py
        - src/roboagent_study/data
        - src/roboagent_study/policies
        - src/roboagent_study/training
      outs:
        - runs/${key}:
            persist: true       # a killed stage continues from its last.pt (train --continue: same config,
                                # code and data, else it starts over); no wall clock in it: the eval stages
                                # depend on it, and the same run trained again is the same bytes
        - runs/timings/${key}:  # the run's wall clock (timings.csv, train.log, clock.json): no stage's dep
            persist: true
        - results/training/${key}_metrics.csv:
            cache: false
        - results/training/${key}_run.json:   # machine, threads, precision, steps, epochs, snapshots (not a metric)
            cache: false
        - results/timings/train_${key}.json:   # wall seconds, samples/s, snapshots' wall time: no stage's dep
            cache: false
      metrics:                  # final validation loss, samples seen (deterministic: no times)
        - results/training/${key}_summary.json:
            cache: false

  train_plasticity:
    foreach: ${plasticity_runs}
    do:
      cmd: >-
        roboagent-study train --from-params ${key} --run-dir runs/${key} --timings runs/timings/${key} --continue
        && roboagent-study train-summary ${key} --metrics runs/${key}/metrics.csv --timings runs/timings/${key}
        --out results/training
      deps:
        - build/params/train_plasticity/${key}.json
        - data/plasticity
        - data/plasticity_aug
        - src/roboagent_study/__init__.py
        - src/roboagent_study/constants.py
        - src/roboagent_study/params.py
        - src/roboagent_study/machine.py
        - src/roboagent_study/data
        - src/roboagent_study/policies
        - src/roboagent_study/training
      outs:
        - runs/${key}:
            persist: true       # a killed stage continues from its last.pt (train --continue: same config,
                                # code and data, else it starts over); no wall clock in it: the eval stages
                                # depend on it, and the same run trained again is the same bytes
        - runs/timings/${key}:  # the run's wall clock (timings.csv, train.log, clock.json): no stage's dep
            persist: true
        - results/training/${key}_metrics.csv:
            cache: false
        - results/training/${key}_run.json:   # machine, threads, precision, steps, epochs, snapshots (not a metric)
            cache: false
        - results/timings/train_${key}.json:   # wall seconds, samples/s, snapshots' wall time: no stage's dep
            cache: false
      metrics:                  # final validation loss, samples seen (deterministic: no times)
        - results/training/${key}_summary.json:
            cache: false

  finetune:
    foreach: ${finetune_runs}
    do:
      cmd: >-
        roboagent-study train --from-params ${key} --run-dir runs/${key} --timings runs/timings/${key} --continue
        && roboagent-study train-summary ${key} --metrics runs/${key}/metrics.csv --timings runs/timings/${key}
        --out results/training
      deps:
        - build/params/finetune/${key}.json
        - runs/${item.init_from}
        - data/roboset_sim
        - data/augmented
        - data/plasticity
        - data/plasticity_aug
        - src/roboagent_study/__init__.py
        - src/roboagent_study/constants.py
        - src/roboagent_study/params.py
        - src/roboagent_study/machine.py
        - src/roboagent_study/data
        - src/roboagent_study/policies
        - src/roboagent_study/training
      outs:
        - runs/${key}:
            persist: true       # a killed stage continues from its last.pt (train --continue: same config,
                                # code and data, else it starts over); no wall clock in it: the eval stages
                                # depend on it, and the same run trained again is the same bytes
        - runs/timings/${key}:  # the run's wall clock (timings.csv, train.log, clock.json): no stage's dep
            persist: true
        - results/training/${key}_metrics.csv:
            cache: false
        - results/training/${key}_run.json:   # machine, threads, precision, steps, epochs, snapshots (not a metric)
            cache: false
        - results/timings/train_${key}.json:   # wall seconds, samples/s, snapshots' wall time: no stage's dep
            cache: false
      metrics:                  # final validation loss, samples seen (deterministic: no times)
        - results/training/${key}_summary.json:
            cache: false

  eval:
    foreach: ${evals}
    do:
      # --continue: a killed stage keeps its finished episodes (persist) and runs the rest; rows of another
      # checkpoint, config or code are deleted first
      cmd: roboagent-study evaluate --from-params ${key} --continue --timings results/timings/eval_${key}.json
      deps:
        - build/params/eval/${key}.json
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
      outs:
        - results/evaluation/${key}/episodes.csv:
            cache: false
            persist: true
        - results/timings/eval_${key}.json:   # where this call's time went: no stage's dep (the notebooks
            cache: false                       # depend on results/evaluation, whose files hold no time)
        - results/evaluation/${key}/eval_config.json:   # what the rows are of (resume checks it)
            cache: false
            persist: true
        - results/evaluation/${key}/tables.json:   # intervals, episodes; per level, condition, task, activity
            cache: false
        - results/evaluation/${key}/videos:
            persist: true
      metrics:                  # the success rate per level (and condition): one column each in dvc exp show
        - results/evaluation/${key}/summary.json:
            cache: false

  search:
    foreach: ${searches}
    do:
      cmd: roboagent-study search --from-params ${key} --run-root runs/search_${key} --out results/search
      deps:
        - build/params/search/${key}.json
        - data/roboset_sim
        - src/roboagent_study/__init__.py
        - src/roboagent_study/constants.py
        - src/roboagent_study/params.py
        - src/roboagent_study/machine.py
        - src/roboagent_study/data
        - src/roboagent_study/policies
        - src/roboagent_study/training
      outs:
        - runs/search_${key}
        - results/search/${key}.csv:
            cache: false
        - results/search/${key}.json:
            cache: false
        - results/timings/search_${key}.json:   # the grid's wall times: no stage's dep
            cache: false

  audit:                        # does each task need the policy? (hold / random / expert stand-ins)
    cmd: roboagent-study audit --from-params --quiet --timings results/timings/audit
    deps:
      - build/params/audit.json
      - src/roboagent_study/__init__.py
      - src/roboagent_study/constants.py
      - src/roboagent_study/params.py
      - src/roboagent_study/sim
      - src/roboagent_study/experts
      - src/roboagent_study/data
      - src/roboagent_study/policies
      - src/roboagent_study/training
      - src/roboagent_study/evaluation
    outs:
      - results/audit:
          cache: false
      - results/timings/audit:  # each folder's times: no stage's dep
          cache: false

  training_report:                 # notebooks/03_training.py
    cmd: roboagent-study notebook 03_training
    deps:
      - build/params/training_report.json
      - results/training
      - results/search
      - results/evaluation
      - notebooks/03_training.py
      - reference
      - src/roboagent_study/__init__.py
      - src/roboagent_study/constants.py
      - src/roboagent_study/params.py
      - src/roboagent_study/machine.py
      - src/roboagent_study/notebooks.py
      - src/roboagent_study/reference.py
      - src/roboagent_study/sim
      - src/roboagent_study/data
      - src/roboagent_study/policies
      - src/roboagent_study/training
      - src/roboagent_study/evaluation
      - src/roboagent_study/analysis/__init__.py
      - src/roboagent_study/analysis/captions.py
      - src/roboagent_study/analysis/claims.py
      - src/roboagent_study/analysis/config.py
      - src/roboagent_study/analysis/figures.py
      - src/roboagent_study/analysis/outputs.py
      - src/roboagent_study/analysis/generations.py
      - src/roboagent_study/analysis/report.py
      - src/roboagent_study/analysis/stats.py
      - src/roboagent_study/analysis/study.py
      - src/roboagent_study/analysis/study_figs.py
      - src/roboagent_study/analysis/training_figs.py
    outs:
      - build/notebooks/03_training.ipynb
      - results/notebooks/03_training.ipynb:   # the executed copy kept in git (figures inline, at most 3 MB)
          cache: false
      - results/figures/training_curves.png: {cache: false}
      - results/figures/training_curves.pdf: {cache: false}
      - results/figures/training_time.png: {cache: false}
      - results/figures/training_time.pdf: {cache: false}
      - results/tables/training_times.csv: {cache: false}
      - results/tables/training_times.md: {cache: false}
      - results/tables/budgets.csv: {cache: false}
      - results/tables/budgets.md: {cache: false}
      - results/tables/hyperparameters.csv: {cache: false}
      - results/tables/hyperparameters.md: {cache: false}
      - results/tables/search.csv: {cache: false}
      - results/tables/search.md: {cache: false}
      - results/tables/training_time.csv: {cache: false}
      - results/tables/training_time.md: {cache: false}
      - results/tables/training_doublings.csv: {cache: false}
      - results/tables/training_doublings.md: {cache: false}

  evaluation_report:                 # notebooks/04_evaluation.py
    cmd: roboagent-study notebook 04_evaluation
    deps:
      - build/params/evaluation_report.json
      - results/evaluation
      - results/audit
      - notebooks/04_evaluation.py
      - reference
      - src/roboagent_study/__init__.py
      - src/roboagent_study/constants.py
      - src/roboagent_study/params.py
      - src/roboagent_study/machine.py
      - src/roboagent_study/notebooks.py
      - src/roboagent_study/reference.py
      - src/roboagent_study/sim
      - src/roboagent_study/experts
      - src/roboagent_study/data
      - src/roboagent_study/augment
      - src/roboagent_study/policies
      - src/roboagent_study/training
      - src/roboagent_study/evaluation
      - src/roboagent_study/analysis/__init__.py
      - src/roboagent_study/analysis/captions.py
      - src/roboagent_study/analysis/claims.py
      - src/roboagent_study/analysis/config.py
      - src/roboagent_study/analysis/figures.py
      - src/roboagent_study/analysis/outputs.py
      - src/roboagent_study/analysis/protocol.py
      - src/roboagent_study/analysis/generations.py
      - src/roboagent_study/analysis/report.py
      - src/roboagent_study/analysis/stats.py
      - src/roboagent_study/analysis/study.py
      - src/roboagent_study/analysis/study_figs.py
      - src/roboagent_study/analysis/videos.py
    outs:
      - build/notebooks/04_evaluation.ipynb
      - results/notebooks/04_evaluation.ipynb:   # the executed copy kept in git (figures inline, at most 3 MB)
          cache: false
      - results/videos:         # a few rollout GIFs, kept in git (report.videos_max_mb)
          cache: false
      - results/figures/l1_comparison.png: {cache: false}
      - results/figures/l1_comparison.pdf: {cache: false}
      - results/figures/levels_l1_l3.png: {cache: false}
      - results/figures/levels_l1_l3.pdf: {cache: false}
      - results/figures/l4.png: {cache: false}
      - results/figures/l4.pdf: {cache: false}
      - results/figures/activities_by_level.png: {cache: false}
      - results/figures/activities_by_level.pdf: {cache: false}
      - results/figures/skills.png: {cache: false}
      - results/figures/skills.pdf: {cache: false}
      - results/figures/universal_per_task.png: {cache: false}
      - results/figures/universal_per_task.pdf: {cache: false}
      - results/figures/robustness.png: {cache: false}
      - results/figures/robustness.pdf: {cache: false}
      - results/figures/whole_activities.png: {cache: false}
      - results/figures/whole_activities.pdf: {cache: false}
      - results/figures/rollout_strip.png: {cache: false}
      - results/figures/rollout_strip.pdf: {cache: false}
      - results/tables/evaluations.csv: {cache: false}
      - results/tables/evaluations.md: {cache: false}
      - results/tables/main_by_level.csv: {cache: false}
      - results/tables/main_by_level.md: {cache: false}
      - results/tables/l1_comparison.csv: {cache: false}
      - results/tables/l1_comparison.md: {cache: false}
      - results/tables/l4_by_task.csv: {cache: false}
      - results/tables/l4_by_task.md: {cache: false}
      - results/tables/activity_by_level.csv: {cache: false}
      - results/tables/activity_by_level.md: {cache: false}
      - results/tables/skill_by_level.csv: {cache: false}
      - results/tables/skill_by_level.md: {cache: false}
      - results/tables/universal_per_task.csv: {cache: false}
      - results/tables/universal_per_task.md: {cache: false}
      - results/tables/robustness.csv: {cache: false}
      - results/tables/robustness.md: {cache: false}
      - results/tables/whole_activities.csv: {cache: false}
      - results/tables/whole_activities.md: {cache: false}
      - results/tables/activity_progress.csv: {cache: false}
      - results/tables/activity_progress.md: {cache: false}
      - results/tables/seeds.csv: {cache: false}
      - results/tables/seeds.md: {cache: false}

  ablations_report:                 # notebooks/05_ablations.py
    cmd: roboagent-study notebook 05_ablations
    deps:
      - build/params/ablations_report.json
      - results/evaluation
      - notebooks/05_ablations.py
      - reference
      - src/roboagent_study/__init__.py
      - src/roboagent_study/constants.py
      - src/roboagent_study/params.py
      - src/roboagent_study/machine.py
      - src/roboagent_study/notebooks.py
      - src/roboagent_study/reference.py
      - src/roboagent_study/sim
      - src/roboagent_study/data
      - src/roboagent_study/policies
      - src/roboagent_study/training
      - src/roboagent_study/evaluation
      - src/roboagent_study/analysis/__init__.py
      - src/roboagent_study/analysis/captions.py
      - src/roboagent_study/analysis/claims.py
      - src/roboagent_study/analysis/config.py
      - src/roboagent_study/analysis/figures.py
      - src/roboagent_study/analysis/outputs.py
      - src/roboagent_study/analysis/generations.py
      - src/roboagent_study/analysis/report.py
      - src/roboagent_study/analysis/stats.py
      - src/roboagent_study/analysis/study.py
      - src/roboagent_study/analysis/study_figs.py
    outs:
      - build/notebooks/05_ablations.ipynb
      - results/notebooks/05_ablations.ipynb:   # the executed copy kept in git (figures inline, at most 3 MB)
          cache: false
      - results/figures/ablations.png: {cache: false}
      - results/figures/ablations.pdf: {cache: false}
      - results/figures/data_size.png: {cache: false}
      - results/figures/data_size.pdf: {cache: false}
      - results/tables/ablations.csv: {cache: false}
      - results/tables/ablations.md: {cache: false}
      - results/tables/data_size.csv: {cache: false}
      - results/tables/data_size.md: {cache: false}

  plasticity_report:                 # notebooks/06_plasticity.py
    cmd: roboagent-study notebook 06_plasticity
    deps:
      - build/params/plasticity_report.json
      - results/evaluation
      - notebooks/06_plasticity.py
      - reference
      - src/roboagent_study/__init__.py
      - src/roboagent_study/constants.py
      - src/roboagent_study/params.py
      - src/roboagent_study/machine.py
      - src/roboagent_study/notebooks.py
      - src/roboagent_study/reference.py
      - src/roboagent_study/sim
      - src/roboagent_study/data
      - src/roboagent_study/policies
      - src/roboagent_study/training
      - src/roboagent_study/evaluation
      - src/roboagent_study/analysis/__init__.py
      - src/roboagent_study/analysis/captions.py
      - src/roboagent_study/analysis/claims.py
      - src/roboagent_study/analysis/config.py
      - src/roboagent_study/analysis/figures.py
      - src/roboagent_study/analysis/outputs.py
      - src/roboagent_study/analysis/generations.py
      - src/roboagent_study/analysis/report.py
      - src/roboagent_study/analysis/stats.py
      - src/roboagent_study/analysis/study.py
      - src/roboagent_study/analysis/study_figs.py
    outs:
      - build/notebooks/06_plasticity.ipynb
      - results/notebooks/06_plasticity.ipynb:   # the executed copy kept in git (figures inline, at most 3 MB)
          cache: false
      - results/figures/plasticity_new_task.png: {cache: false}
      - results/figures/plasticity_new_task.pdf: {cache: false}
      - results/figures/plasticity_original.png: {cache: false}
      - results/figures/plasticity_original.pdf: {cache: false}
      - results/figures/plasticity_activities.png: {cache: false}
      - results/figures/plasticity_activities.pdf: {cache: false}
      - results/figures/heat_soup_single_vs_multi.png: {cache: false}
      - results/figures/heat_soup_single_vs_multi.pdf: {cache: false}
      - results/tables/plasticity_new_task.csv: {cache: false}
      - results/tables/plasticity_new_task.md: {cache: false}
      - results/tables/plasticity_original.csv: {cache: false}
      - results/tables/plasticity_original.md: {cache: false}
      - results/tables/plasticity_activities.csv: {cache: false}
      - results/tables/plasticity_activities.md: {cache: false}
      - results/tables/heat_soup.csv: {cache: false}
      - results/tables/heat_soup.md: {cache: false}

  report:                       # notebooks/07_report.py: the claims' verdicts, REPORT.md and SUMMARY.md
    cmd: roboagent-study notebook 07_report
    deps:
      - build/params/report.json
      - results/evaluation
      - results/training
      - results/search
      - results/audit
      - results/augmentation/metrics.json
      - results/augmentation/details.json
      - results/dataset
      - results/videos                              # the GIFs REPORT.md shows
      - data/roboset_sim/collect_summary.json       # SUMMARY's dataset sizes (the stage-time table also reads
      - data/plasticity/collect_summary.json        # results/timings/*.json: times only, no dep, so a re-run's
                                                    # new wall times re-run nothing)
      # the figures REPORT.md links (the notebooks 03-06 write them)
      - results/figures/training_curves.png
      - results/figures/training_time.png
      - results/figures/l1_comparison.png
      - results/figures/levels_l1_l3.png
      - results/figures/l4.png
      - results/figures/activities_by_level.png
      - results/figures/skills.png
      - results/figures/universal_per_task.png
      - results/figures/robustness.png
      - results/figures/whole_activities.png
      - results/figures/rollout_strip.png
      - results/figures/ablations.png
      - results/figures/data_size.png
      - results/figures/plasticity_new_task.png
      - results/figures/plasticity_original.png
      - results/figures/plasticity_activities.png
      - results/figures/heat_soup_single_vs_multi.png
      - notebooks/07_report.py
      - reference
      - src/roboagent_study/__init__.py
      - src/roboagent_study/constants.py
      - src/roboagent_study/params.py
      - src/roboagent_study/machine.py
      - src/roboagent_study/notebooks.py
      - src/roboagent_study/reference.py
      - src/roboagent_study/sim
      - src/roboagent_study/experts
      - src/roboagent_study/data
      - src/roboagent_study/augment
      - src/roboagent_study/policies
      - src/roboagent_study/training
      - src/roboagent_study/evaluation
      - src/roboagent_study/analysis/__init__.py
      - src/roboagent_study/analysis/captions.py
      - src/roboagent_study/analysis/claims.py
      - src/roboagent_study/analysis/config.py
      - src/roboagent_study/analysis/figures.py
      - src/roboagent_study/analysis/outputs.py
      - src/roboagent_study/analysis/protocol.py
      - src/roboagent_study/analysis/generations.py
      - src/roboagent_study/analysis/report.py
      - src/roboagent_study/analysis/stats.py
      - src/roboagent_study/analysis/study.py
      - src/roboagent_study/analysis/study_figs.py
      - src/roboagent_study/analysis/summary.py
    outs:
      - build/notebooks/07_report.ipynb
      - results/notebooks/07_report.ipynb:   # the executed copy kept in git (figures inline, at most 3 MB)
          cache: false
      - results/figures/run_times.png: {cache: false}
      - results/figures/run_times.pdf: {cache: false}
      - results/tables/claims.csv: {cache: false}
      - results/tables/claims.md: {cache: false}
      - results/tables/paper_vs_ours.csv: {cache: false}
      - results/tables/paper_vs_ours.md: {cache: false}
      - results/tables/power.csv: {cache: false}
      - results/tables/power.md: {cache: false}
      - results/tables/run_times.csv: {cache: false}
      - results/tables/run_times.md: {cache: false}
      - results/REPORT.md:
          cache: false
      - results/SUMMARY.md:       # the measured figures the README links to (analysis/summary.py)
          cache: false
