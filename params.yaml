# The whole study's sizes and switches. `scale` picks a profile (below) merged over these
# sections: smoke (minutes, used by the tests), default (a 2-core CPU, committed results),
# paper (the paper's hyper-parameters, for a GPU). Switch with `dvc exp run -S scale=smoke`.
scale: default
seed: 0

collect:
  out: data/roboset_sim
  tasks: [$train]           # every training task (38); or task names and sets (see task_sets)
  demos_per_task: 20        # Pick / Place tasks get 1.5x (about 40% of trajectories); 20, not 24: the study's 180 minutes
  scenes: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
  image_size: [72, 128]     # RoboSet's 240x424 aspect; sides divisible by 8 train 4x faster
  depth: true
  workers: 0                # 0 = all cores

dataset_report:
  out: results/dataset
  sample_tasks: [pick_butter_drawer, flap_open_oven]

# Semantic augmentation (augment/config.py: AugmentConfig documents each field): `n` augmented
# copies of every trajectory, written as RoboSet files under `out`, marked augmented, with their
# prompt. The simulator's segmentation is only used to *measure* the masks (`measure`).
augment:
  out: data/augmented
  results: results/augmentation
  n: 2                      # copies per trajectory; the training data's `augmented_copies` takes 0..n
  fraction: 0.4             # share of the demonstration files augmented: the stage's time (~8 min here)
  modes: [object, background]   # a trajectory's copies cycle through these from a per-trajectory start
  # prompts / object_prompts: the text-prompt banks (default: augment/config.py DEFAULT_PROMPTS,
  # e.g. "a wooden cutting board", "grey granite"; DEFAULT_OBJECT_PROMPTS, e.g. "a grey ceramic object")
  # they name no colour, material or thing of the held-out looks (sim/scenes.py held_out_appearance)
  # fixture_skills / fixture_radius: drawer, oven-door and lever tasks get their object mask from the
  # part's motion (default: augment/config.py FIXTURE_SKILLS, 0.5 m around the hand)
  segmenter: region_growing     # or sam (+ sam_checkpoint: path)
  inpainter: procedural         # or diffusion (+ diffusion_model: local diffusers folder)
  seed: 0
  workers: 0                # 0 = all cores
  measure:                  # mask quality / preservation / consistency, against simulator segmentation
    tasks: [pick_butter_drawer, pick_bowl_table, place_butter_table, pick_cup_table, wipe_counter_r2l,
            uncap_jar, slide_open_drawer, flap_open_oven]
    seeds: [0, 1]
    gallery_task: pick_bowl_table
    gallery_frame: null     # null: the frame where the object shows most
    gallery_cameras: [left, wrist]

# Policies by registry name: their config (see each policy's config dataclass for the meaning
# of every field). The default is a CPU-sized MT-ACT; profiles.paper restores the paper's sizes.
policies:
  mt_act:
    image_hw: [72, 128]
    chunk_size: 20            # paper: 20 (the chunk-size ablation varies it)
    film: true                # paper: FiLM; false = concatenate the embedding (ablation)
    kl_weight: 10.0
    latent_dim: 32
    backbone_widths: [16, 32, 64, 128]   # a quarter-width ResNet-18 (paper: 64..512)
    dim_model: 256            # paper: 512
    # feed-forward 512 and one decoder layer: the same L1 success at equal samples as 1024 / 3 layers on the
    # ablation tasks, for fewer FLOPs a sample (results/benchmarks/levers.json; the release's decoder
    # effectively has one layer too: MTACTConfig.first_layer_only_bug)
    dim_feedforward: 512      # paper: 3200
    n_heads: 8
    n_encoder_layers: 2       # paper: 4
    n_decoder_layers: 1       # paper: 7
    n_vae_encoder_layers: 2
    dropout: 0.1
    temporal_agg_k: 0.01
  single_task_act:            # ACT without language (the oracle): MT-ACT's sizes, one task's data
    image_hw: [72, 128]
    chunk_size: 20
    kl_weight: 10.0
    latent_dim: 32
    backbone_widths: [16, 32, 64, 128]
    dim_model: 256
    dim_feedforward: 512
    n_heads: 8
    n_encoder_layers: 2
    n_decoder_layers: 1
    n_vae_encoder_layers: 2
    dropout: 0.1
    temporal_agg_k: 0.01
  vil:                        # next-step multi-task visual imitation, FiLM-ed backbone
    image_hw: [72, 128]
    chunk_size: 1
    backbone_widths: [16, 32, 64, 128]   # the same quarter-width ResNet-18 as mt_act
    backbone_blocks: [2, 2, 2, 2]
    film: true
    lang_embed_dim: 64
    pooling: spatial_softmax
    n_keypoints: 32
    mlp_hidden: [256, 256]
    dropout: 0.0
    loss: l1
  cacti:                      # CACTI-like per-step policy: unconditioned trunk, language at the MLP
    image_hw: [72, 128]
    chunk_size: 1
    backbone_widths: [16, 32, 64, 128]
    backbone_blocks: [2, 2, 2, 2]
    lang_embed_dim: 64
    pooling: avg
    camera_embed_dim: 64
    mlp_hidden: [512, 512]
    loss: mse
  rt1:                        # RT-1-like: FiLM image tokens, TokenLearner, causal transformer, 256 bins
    image_hw: [72, 128]
    obs_history: 3            # RT-1 reference: 6 (a window of 6 trains 2x slower here)
    backbone_widths: [16, 32, 64, 128]
    backbone_blocks: [1, 1, 1, 1]
    dim_model: 128            # paper: 512 (8 heads x 64)
    n_heads: 4                # paper: 8
    dim_feedforward: 512      # paper: 1024
    n_layers: 2               # paper: 6
    dropout: 0.1
    tokens_per_image: 8
    n_bins: 256               # paper: 256 (searched 64 / 256 / 512)
  bet:                        # BeT-like: k-means clusters + offsets, GPT over a window, focal loss
    image_hw: [72, 128]
    obs_history: 4            # BeT kitchen window: 10
    backbone_widths: [16, 32, 64, 128]
    backbone_blocks: [1, 1, 1, 1]
    dim_model: 128
    n_heads: 4
    dim_feedforward: 512
    n_layers: 2
    dropout: 0.1
    n_clusters: 64            # searched 64 / 256 / 512
    focal_gamma: 2.0

# One trainer for every policy (training/trainer.py: TrainerConfig documents each field).
trainer:
  epochs: 1000
  batch_size: 32              # paper table: 8, release: 64; 32 in bf16 (samples/s against 8 in fp32: results/benchmarks/NOTE.md)
  lr: 2.0e-4                  # paper: 1e-5 for 2000 epochs; a CPU budget needs more (x2 = sqrt of the batch's x4)
  weight_decay: 1.0e-4
  lr_schedule: cosine
  warmup_steps: 100
  precision: auto             # bf16 autocast where the CPU has it natively (AVX-512 BF16 / AMX), else fp32
  channels_last: true         # NHWC convolutions (oneDNN's fast layout)
  grad_clip_norm: 10.0
  time_budget_min: null       # a run of `budgets` stops at its group's budget (samples seen)
  num_threads: null           # null: every core (the run records how many it used)
  val_max_samples: 1000       # the validation pass on 1,000 evenly spaced samples (all 7k: ~1 min)
  eval_every_epochs: 1
  log_every_steps: 50
  seed: 0
  progress: true              # a line every progress_every_s (15 s): samples of the run's total, loss, samples/s, time left
  checkpoint_every_min: 2     # last.pt every 2 minutes too: a killed train stage continues from there (train --continue)

training_data:
  kind: roboset
  dirs: [data/roboset_sim, data/augmented]   # demonstrations + their augmented copies
  augmented_copies: null      # null: every copy the augment stage wrote (augment.n); 0: none
  val_fraction: 0.1
  cache_dir: data/cache       # norm_stats.json + instruction embeddings, beside (not inside) the data

# Named task lists, so a profile can change them in one place. A task list names a set by `$name`
# among its entries, e.g. `data: {tasks: [$ablation]}` of a run, `tasks: [$ablation, $L3]` of an eval.
# Evals and collect also know the registry's sets (sim/task_sets.py): `$activities`, `$<activity>`
# (e.g. `$heat_soup`), `$train`, `$L3`, `$L4`; a set here may not reuse their names.
task_sets:
  ablation: [pick_butter_drawer, place_butter_table, slide_open_drawer, slide_close_drawer,
             flap_open_oven, flap_close_oven, uncap_jar, cap_jar]   # 8 tasks, 7 skills
  # L2 of the main comparison: half of the 38 training tasks with all 12 skills (the 8 ablation tasks
  # + plunge, wipe, slide-in / -out bowl and more picks and places), every activity's tasks among them
  l2_main: [pick_butter_drawer, place_butter_table, slide_open_drawer, slide_close_drawer, flap_open_oven,
            flap_close_oven, uncap_jar, cap_jar, plunge_toaster, wipe_counter_r2l, slide_in_bowl, slide_out_bowl,
            pick_bowl_table, pick_lid_table, pick_teabag_jar, pick_towel_oven, place_bowl_drawer, place_lid_table,
            place_teabag_mug]

# The training budget of each comparison group (training/train.py apply_budget): every run naming
# a budget stops by it alone (a run cannot set max_steps / time_budget_min besides), so a group's
# runs cannot differ in it. One measure each: `samples` (training samples seen: equal compute on
# every method, the same number of updates at batch 8), `epochs` (the paper's equal 2,000 epochs)
# or `minutes` (wall time on this machine). The report tables each run's samples, epochs, steps and
# minutes and flags a group whose runs did not get the same.
budgets:
  # Sized for a 120-150 minute `make repro` on 2 cores with native bf16 (a Xeon with AMX, an AMD EPYC with
  # AVX-512 BF16: MT-ACT ~100 samples/s; an EPYC without AVX-512 trains ~3x slower, see the README). The
  # main comparisons at 30k samples (1.5x the last generation's 20k; RT-1 / BeT ~6-7 min a run there, VIL /
  # CACTI ~1.5), while MT-ACT trains on to `train_to` (runs.mt_act): the study's time goes to the
  # universal policy first (issue 31); the stage times are in results/tables/run_times.md
  main: {samples: 30000}
  # 16k samples on the 8 ablation tasks (2k a task; the lever comparison of results/benchmarks/levers.json
  # measured 68-71% L1 at 24k there, the last generation 8k: 10-15%)
  ablation: {samples: 16000}
  heat_soup: {samples: 4800}     # single-task ACT per task and the one policy for the activity (150 steps)
  plasticity: {samples: 4800}    # fine-tuning vs the new task's single-task policy (150 steps)

# Training runs (DVC stage train@<run>): a policy of `policies` plus overrides of its params, the
# trainer and the training data; `budget` names its group's budget (above); `seeds: [0, 1, 2]`
# trains one run per seed (the first in runs/<run>, the others in runs/<run>/seed<k>; evaluate
# them with an eval of `checkpoint: seed<k>/best.pt` and list them in `report.seeds`).
runs:
  # the universal policy: it trains on past the main budget to `train_to` (300k samples, ~33 min at ~150
  # samples/s) and keeps budget.pt, its weights at the main budget, which the equal-budget comparisons
  # evaluate (evals.mt_act_budget); its snapshots by samples seen (15k, 60k, 120k) with budget.pt and the final
  # weights are the training-time sweep (report.training_time), the same run's weights at 5 points. 300k: the
  # generation before trained this recipe to 200k, its sweep (L1 on the first 3 episodes of every task, the
  # final on all 10) rose by about 19 points a doubling from 60k to 200k and ended under 60% L1; 300k is
  # 0.6 of a doubling more, what the 120-150 minutes of the whole study leave on a fast machine (the
  # estimate of `python -m roboagent_study.analysis.estimate` printed ~128 min here at 162 samples/s)
  # MT-ACT's learning rate: 5e-4 against the trainer's 2e-4 and stem_maxpool off, each trained 9 min side by
  # side on the 8 ablation tasks' demonstrations: L1 18/40 against 4/40 and 0/40 (notes in
  # results/benchmarks/NOTE.md); every MT-ACT and single-task ACT run takes it (&act_trainer)
  mt_act: {policy: mt_act, budget: main, train_to: {samples: 300000},
           trainer: {lr: 5.0e-4, snapshot_samples: [15000, 60000, 120000]}}
  mt_act_noaug: {policy: mt_act, budget: main, data: {augmented_copies: 0}, trainer: &act_trainer {lr: 5.0e-4}}
  # baselines (paper: VIL and RT-1 without augmentation, CACTI with its scene augmentations)
  vil: {policy: vil, budget: main, data: {augmented_copies: 0}, trainer: {lr: 3.0e-4}}
  cacti: {policy: cacti, budget: main, trainer: {lr: 3.0e-4}}
  rt1: {policy: rt1, budget: main, data: {augmented_copies: 0}}
  bet: {policy: bet, budget: main, data: {augmented_copies: 0}}
  # ablations, on the 8 ablation tasks at one short budget (abl_base: chunk 20, FiLM, 2 copies), with
  # MT-ACT's recipe (the one compared on these tasks at about this budget)
  abl_base: &abl {policy: mt_act, budget: ablation, data: &abl_data {tasks: [$ablation]},
                  trainer: &abl_trainer {lr: 5.0e-4}}
  # the other ablations: abl_base's recipe with one change each. Nested sections merge (`{<<: *abl_data}`)
  # rather than alias: `dvc exp run -S` writes every run's values back, and a shared one would be overwritten
  abl_film_off: {<<: *abl, params: {film: false}, data: {<<: *abl_data}, trainer: {<<: *abl_trainer}}
  abl_chunk10: {<<: *abl, params: {chunk_size: 10}, data: {<<: *abl_data}, trainer: {<<: *abl_trainer}}
  abl_chunk40: {<<: *abl, params: {chunk_size: 40}, data: {<<: *abl_data}, trainer: {<<: *abl_trainer}}
  abl_aug0: {<<: *abl, data: {<<: *abl_data, augmented_copies: 0}, trainer: {<<: *abl_trainer}}
  abl_aug1: {<<: *abl, data: {<<: *abl_data, augmented_copies: 1}, trainer: {<<: *abl_trainer}}
  # Success against data size (beyond the paper; not in the default study, for its time budget): add
  #   abl_frac25: {<<: *abl, data: {<<: *abl_data, augmented_copies: 0, trajectory_fraction: 0.25},
  #                trainer: {<<: *abl_trainer}}
  # with an eval `abl_frac25: {run: abl_frac25, levels: [L1], tasks: [$ablation], episodes: 5}` and
  # `report.data_size: {0.25: abl_frac25, 1.0: abl_aug0}`.
  # single vs multi-task on Heat Soup: one single-task ACT per task, one policy for the activity
  sta_flap_open_oven: {policy: single_task_act, budget: heat_soup, data: {tasks: [flap_open_oven]},
                      trainer: {<<: *act_trainer}}
  sta_pick_bowl_table: {policy: single_task_act, budget: heat_soup, data: {tasks: [pick_bowl_table]},
                       trainer: {<<: *act_trainer}}
  sta_slide_in_bowl: {policy: single_task_act, budget: heat_soup, data: {tasks: [slide_in_bowl]},
                     trainer: {<<: *act_trainer}}
  sta_flap_close_oven: {policy: single_task_act, budget: heat_soup, data: {tasks: [flap_close_oven]},
                       trainer: {<<: *act_trainer}}
  # (the Heat Soup activity's tasks, $heat_soup of the evals: training knows params.yaml's task_sets only)
  heat_soup_multi: {policy: mt_act, budget: heat_soup, trainer: {<<: *act_trainer},
                    data: {tasks: [flap_open_oven, pick_bowl_table, slide_in_bowl, flap_close_oven]}}

# Runs on the plasticity task's data (DVC stage train_plasticity@<run>).
plasticity_runs:
  # a single-task policy on the augmented new-task data only
  sta_place_toast_oven: {policy: single_task_act, budget: plasticity, trainer: {<<: *act_trainer},
                         data: {dirs: [data/plasticity, data/plasticity_aug]}}

# Runs that start from another run's weights and normalisation (DVC stage finetune@<run>).
finetune_runs:
  # plasticity: 1/10 of the original data plus the new task (50 demos x 4 augmentations)
  mt_act_plastic:
    policy: mt_act
    init_from: mt_act
    data: {dirs: [data/roboset_sim, data/augmented, data/plasticity, data/plasticity_aug],
           trajectory_fraction: 0.1, task_fractions: {place_toast_oven: 1.0}}
    budget: plasticity
    trainer: {warmup_steps: 0, lr: 5.0e-5}

# The new task's demonstrations (collect + augment, as for the main data).
plasticity:
  collect: {out: data/plasticity, tasks: [place_toast_oven], demos_per_task: 33}   # x1.5 for Place: 50 demos
  augment: {out: data/plasticity_aug, n: 4, fraction: 1.0}   # every new-task demonstration: 50 + 200

# Hyper-parameter searches by validation loss, as the paper chose RT-1's and BeT's (DVC stage
# search@<name>, training/search.py): the paper's grid (action size 64 / 256 / 512 x learning rate
# 1e-3 / 1e-4 x weight decay 1e-2 / 1e-3 / 1e-4, 18 points) over the run's own config, every point
# trained the same fixed number of steps (steps, not minutes: the ranking does not depend on the
# machine's load) on the ablation tasks' demonstrations. The study's runs keep the paper's choice;
# the report puts what the search chose beside it (results/search/<name>.json).
searches:
  rt1: {run: rt1, grid: paper, data: {dirs: [data/roboset_sim], tasks: [$ablation]},
        trainer: {max_steps: 20, time_budget_min: null, warmup_steps: 0, batch_size: 8}}
  bet: {run: bet, grid: paper, data: {dirs: [data/roboset_sim], tasks: [$ablation]},
        trainer: {max_steps: 20, time_budget_min: null, warmup_steps: 0, batch_size: 8}}

# Rollouts (evaluation/config.py: EvalConfig documents each field).
evaluation:
  levels: [L1, L2, L3, L4]   # L3: the held-out tasks, L4: the unseen kitchen's 3 tasks
  episodes: 10                # paper: 10 trials per task
  workers: 0                  # 0 = all cores
  envs_per_worker: 4          # batched policy calls: the policy's share of a step falls
  videos_per_level: 2

# Evaluations (DVC stage eval@<name>, rows in results/evaluation/<name>/): a training run plus
# options over `evaluation`. Every method is evaluated on the same episodes (a task's scene seeds
# depend on the task, level and episode only), so the report pairs them. Main comparisons: L1 on
# all 38 tasks, L2 on `l2_main` (19 tasks, all 12 skills; ~10 min more than the 8 ablation tasks).
evals:
  # MT-ACT at the main budget (budget.pt of its run) in the equal-budget comparisons (report.roles.mt_act),
  # and its final weights, the universal policy, on the 38 tasks at L1 (the per-task table, the target)
  mt_act_budget: {run: mt_act, checkpoint: budget.pt, tasks_by_level: &main_l2 {L2: [$l2_main]}}
  mt_act: {run: mt_act, levels: [L1]}
  mt_act_noaug: {run: mt_act_noaug, tasks_by_level: {<<: *main_l2}}
  # the baselines on the first 3 of MT-ACT's 10 episodes of every task (the study's time budget; their L1
  # gaps to MT-ACT were 25 points and more, which 114 episodes detect): the comparisons pair them on those
  vil: {run: vil, tasks_by_level: {<<: *main_l2}, episodes: 3}
  cacti: {run: cacti, tasks_by_level: {<<: *main_l2}, episodes: 3}
  rt1: {run: rt1, tasks_by_level: {<<: *main_l2}, episodes: 3}
  bet: {run: bet, tasks_by_level: {<<: *main_l2}, episodes: 3}
  # success against training: the universal policy's weights at 15k, 60k and 120k samples seen (with
  # budget.pt at 30k and the final 300k: report.training_time), on the first 3 of its 10 episodes of every task
  mt_act_15k: {run: mt_act, checkpoint: snapshot_15000samples.pt, levels: [L1], episodes: 3, videos_per_level: 0}
  mt_act_60k: {run: mt_act, checkpoint: snapshot_60000samples.pt, levels: [L1], episodes: 3, videos_per_level: 0}
  mt_act_120k: {run: mt_act, checkpoint: snapshot_120000samples.pt, levels: [L1], episodes: 3, videos_per_level: 0}
  mt_act_robustness: {run: mt_act, levels: [L1], tasks: [$heat_soup], episodes: 5,
                      conditions: [none, blocked_1, blocked_2, blocked_3, perturbed], videos_per_level: 1}
  mt_act_activities: {run: mt_act, levels: [L1], tasks: [], activities: all, episodes: 5, videos_per_level: 1}
  # the ablations: the 8 ablation tasks at L1 / L2 and the held-out tasks at L3, 5 episodes each (40 a level
  # detect about 30 points; FiLM's 5-10 would need 700-1,500 a level: beyond this study's budget)
  abl_base: &abl_eval {run: abl_base, levels: [L1, L2, L3], tasks: [$ablation, $L3], episodes: 5,
                       videos_per_level: 0}
  abl_film_off: {<<: *abl_eval, run: abl_film_off}
  abl_chunk10: {<<: *abl_eval, run: abl_chunk10}
  abl_chunk40: {<<: *abl_eval, run: abl_chunk40}
  abl_aug0: {<<: *abl_eval, run: abl_aug0}
  abl_aug1: {<<: *abl_eval, run: abl_aug1}
  sta_flap_open_oven: {run: sta_flap_open_oven, levels: [L1], tasks: [flap_open_oven], videos_per_level: 0}
  sta_pick_bowl_table: {run: sta_pick_bowl_table, levels: [L1], tasks: [pick_bowl_table], videos_per_level: 0}
  sta_slide_in_bowl: {run: sta_slide_in_bowl, levels: [L1], tasks: [slide_in_bowl], videos_per_level: 0}
  sta_flap_close_oven: {run: sta_flap_close_oven, levels: [L1], tasks: [flap_close_oven], videos_per_level: 0}
  heat_soup_multi: {run: heat_soup_multi, levels: [L1], tasks: [$heat_soup], videos_per_level: 0}
  plastic_new_task: {run: mt_act_plastic, levels: [L1, L2, L3], tasks: [place_toast_oven], videos_per_level: 1}
  plastic_single: {run: sta_place_toast_oven, levels: [L1, L2, L3], tasks: [place_toast_oven], videos_per_level: 0}
  plastic_activities: {run: mt_act_plastic, levels: [L1], tasks: [], activities: all, episodes: 5, videos_per_level: 0}
  # the 38 original tasks after fine-tuning, on the first 3 of mt_act's L1 episodes of each
  plastic_original: {run: mt_act_plastic, levels: [L1], episodes: 3, videos_per_level: 0}

# The task audit (DVC stage audit, evaluation/audit.py): the hold, random and expert stand-ins on
# every task at every level it is valid for. A task the hold stand-in solves, or the random one on
# 5% of its episodes or more, does not need the policy; the expert shows it can be done. The
# stand-ins do not look at the images: no camera is rendered.
audit:
  out: results/audit
  episodes: {hold: 1, random: 4, expert: 1}
  # where chance could succeed (Place: letting go anywhere; Slide-Open: shoving the drawer), 20 random
  # episodes: one success in them is already 5%
  skill_episodes: {random: {Place: 20, Slide-Open: 20}}
  workers: 0                # 0 = all cores

# The figures, tables and REPORT.md (notebooks/03_training.py to 07_report.py): which evaluation plays which role.
report:
  out: results
  main: {mt_act_budget: MT-ACT, mt_act_noaug: MT-ACT (no aug), vil: VIL, cacti: CACTI-like, rt1: RT-1-like,
         bet: BeT-like}
  # the claims' MT-ACT: at the main budget, as every method it is compared with; the universal policy (the
  # per-task table, the target) is its final weights
  roles: {mt_act: mt_act_budget, universal: mt_act}
  ablations:
    film: {FiLM: abl_base, concat: abl_film_off}
    chunk_size: {10: abl_chunk10, 20: abl_base, 40: abl_chunk40}
    augmentations: {0: abl_aug0, 1: abl_aug1, 2: abl_base}
  robustness: mt_act_robustness
  activities: mt_act_activities
  plasticity: {finetuned: plastic_new_task, single_task: plastic_single, activities_before: mt_act_activities,
               activities_after: plastic_activities, original_before: mt_act, original_after: plastic_original,
               new_task: place_toast_oven}
  heat_soup: {single_task: [sta_flap_open_oven, sta_pick_bowl_table, sta_slide_in_bowl, sta_flap_close_oven],
              single_activity: heat_soup_multi, universal: mt_act}
  hyperparameter_runs: [mt_act, rt1]
  # minutes -> eval (L1); final: the run's measured minutes. Keys are strings: DVC sorts a params
  # section's keys, and numbers and words do not sort together.
  training_time: {"15000": mt_act_15k, "30000": mt_act_budget, "60000": mt_act_60k, "120000": mt_act_120k,
                  final: mt_act}
  data_size: {}               # trajectory fraction -> eval (L1); the data-size runs are off by default (runs)
  time_budget_min: 180        # the issue's budget for the whole default study on 2 cores
  target_success: 0.6         # the study's goal for MT-ACT at L1 on this machine (not a paper number)
  videos_per_level: 2         # rollout GIFs of the universal policy kept in git (results/videos), per level
  videos_max_mb: 5            # ... all together at most this size (downsized to fit)

profiles:
  smoke:
    augment:
      n: 1
      workers: 1              # in-process (a few files: spawning workers costs more than it saves)
      measure: {tasks: [pick_butter_drawer], seeds: [0]}
    collect:
      tasks: [slide_open_drawer_l2r, pick_butter_drawer, flap_open_oven, pick_bowl_table, slide_in_bowl,
              flap_close_oven]
      demos_per_task: 2
      scenes: [1, 2]
      image_size: [40, 72]
    plasticity:
      collect: {demos_per_task: 2}
      augment: {n: 1}
    task_sets:
      ablation: [pick_butter_drawer, flap_open_oven]
      l2_main: [pick_butter_drawer, flap_open_oven]
    budgets: {main: {samples: 48}, ablation: {samples: 48}, heat_soup: {samples: 48}, plasticity: {samples: 48}}
    training_data: {val_fraction: 0.2}
    runs:
      mt_act: {train_to: {samples: 128}, trainer: {snapshot_samples: [16, 64, 96]}}   # the snapshot evals run too
    report: {time_budget_min: 10}
    audit: {tasks: [slide_open_drawer_l2r, pick_butter_drawer, flap_open_oven], levels: [L1], horizon: 8,
            episodes: {random: 1}, workers: 1}
    searches:                 # two points each: the smoke run checks the plumbing
      rt1: {grid: {policy.n_bins: [16, 32]}, trainer: {max_steps: 2}}
      bet: {grid: {policy.n_clusters: [4, 8]}, trainer: {max_steps: 2}}
    evals:                    # one episode each (the specs' own counts are for the real scales), fewer tasks
      # a free object's push is always applied; an opening task's door at its closed limit is not
      mt_act_robustness: {episodes: 1, tasks: [pick_bowl_table]}
      vil: &smoke_one {episodes: 1}   # the default's 3-episode baselines: the smoke's one
      cacti: {<<: *smoke_one}
      rt1: {<<: *smoke_one}
      bet: {<<: *smoke_one}
      plastic_original: {<<: *smoke_one}
      mt_act_activities: {<<: *smoke_one}   # the six activities once each
      plastic_activities: {<<: *smoke_one}
      abl_base: &smoke_abl {episodes: 1, tasks: [$ablation, pick_banana_drawer]}   # one held-out task at L3
      abl_film_off: {<<: *smoke_abl}
      abl_chunk10: {<<: *smoke_abl}
      abl_chunk40: {<<: *smoke_abl}
      abl_aug0: {<<: *smoke_abl}
      abl_aug1: {<<: *smoke_abl}
      abl_frac25: {episodes: 1}     # the optional data-size runs (see runs)
      abl_frac50: {episodes: 1}
      mt_act_15k: {episodes: 1, checkpoint: snapshot_16samples.pt}
      mt_act_60k: {episodes: 1, checkpoint: snapshot_64samples.pt}
      mt_act_120k: {episodes: 1, checkpoint: snapshot_96samples.pt}
    policies:
      mt_act: {image_hw: [40, 72], backbone_widths: [8, 8, 16, 16], dim_model: 32, dim_feedforward: 64,
               n_heads: 2, n_encoder_layers: 1, n_decoder_layers: 1, n_vae_encoder_layers: 1}
      single_task_act: {image_hw: [40, 72], backbone_widths: [8, 8, 16, 16], dim_model: 32, dim_feedforward: 64,
                        n_heads: 2, n_encoder_layers: 1, n_decoder_layers: 1, n_vae_encoder_layers: 1}
      vil: {image_hw: [40, 72], backbone_widths: [8, 8, 16, 16], backbone_blocks: [1, 1, 1, 1],
            lang_embed_dim: 16, n_keypoints: 8, mlp_hidden: [64, 64]}
      cacti: {image_hw: [40, 72], backbone_widths: [8, 8, 16, 16], backbone_blocks: [1, 1, 1, 1],
              lang_embed_dim: 16, camera_embed_dim: 16, mlp_hidden: [64, 64]}
      rt1: {image_hw: [40, 72], obs_history: 2, backbone_widths: [8, 8, 16, 16], dim_model: 32, n_heads: 2,
            dim_feedforward: 64, n_layers: 1, n_bins: 32}
      bet: {image_hw: [40, 72], obs_history: 2, backbone_widths: [8, 8, 16, 16], dim_model: 32, n_heads: 2,
            dim_feedforward: 64, n_layers: 1, n_clusters: 8}
    trainer: {max_steps: 6, time_budget_min: 2, warmup_steps: 0, num_threads: 1}   # tiny models; tests run beside
    evaluation:
      levels: [L1]
      episodes: 1
      tasks: [slide_open_drawer_l2r, pick_butter_drawer, flap_open_oven]
      horizon: 8              # steps per episode: the smoke run checks the plumbing, not success
      videos_per_level: 1
      workers: 1              # in-process: two spawned workers each import torch (an eval: ~22 s against ~100 s loaded)
  default: {}
  paper:
    report: {time_budget_min: null}   # a GPU's budget is the user's
    augment: {n: 4}           # the paper's plasticity data: 4 augmentations per frame
    policies:
      mt_act: {image_hw: [240, 424], backbone_widths: [64, 128, 256, 512], dim_model: 512,
               dim_feedforward: 3200, n_encoder_layers: 4, n_decoder_layers: 7, n_vae_encoder_layers: 4}
      single_task_act: {image_hw: [240, 424], backbone_widths: [64, 128, 256, 512], dim_model: 512,
                        dim_feedforward: 3200, n_encoder_layers: 4, n_decoder_layers: 7, n_vae_encoder_layers: 4}
      vil: {image_hw: [240, 424], backbone_widths: [64, 128, 256, 512]}
      cacti: {image_hw: [240, 424], backbone_widths: [64, 128, 256, 512]}
      rt1: {image_hw: [240, 424], obs_history: 6, backbone_widths: [64, 128, 256, 512], backbone_blocks: [2, 2, 2, 2],
            dim_model: 512, n_heads: 8, dim_feedforward: 1024, n_layers: 6}
      bet: {image_hw: [240, 424], obs_history: 10, backbone_widths: [64, 128, 256, 512], backbone_blocks: [2, 2, 2, 2],
            dim_model: 512, n_heads: 8, dim_feedforward: 1024, n_layers: 6}
    # the release's optimiser: AdamW at a constant rate, no warm-up; validation on the whole split
    trainer: {epochs: 2000, batch_size: 8, lr: 1.0e-5, lr_schedule: constant, warmup_steps: 0, val_max_samples: null,
              time_budget_min: null, num_threads: null, device: auto}
    # the paper's measure: 2,000 epochs for every method, as the release counts them: its dataset is indexed
    # by trajectory (one random timestep each), so an epoch is one sample per training trajectory
    # (samples: null drops ours)
    budgets:
      main: {samples: null, trajectory_epochs: 2000}
      ablation: {samples: null, trajectory_epochs: 2000}
      heat_soup: {samples: null, trajectory_epochs: 2000}
      plasticity: {samples: null, trajectory_epochs: 2000}
    # Every run gets the paper's recipe: 2000 epochs (the budgets above), no time budget, the batch size
    # and learning rate of the paper's tables. The trainer above is MT-ACT's table (lr 1e-5, batch 8), also
    # for VIL and CACTI, whose recipe the paper does not state; RT-1's table (lr 1e-4, batch 64) for RT-1 and
    # for BeT, which the paper searched over the same grid. Only the runs that set their own learning rate,
    # warm-up or batch are listed (tests/test_profiles.py checks every run's rate and batch at this scale).
    runs:
      # the universal policy is the paper's: 2,000 epochs, its budget.pt the same weights (train_to = budget)
      mt_act: {train_to: {samples: null, trajectory_epochs: 2000}, trainer: &paper_act {lr: 1.0e-5, batch_size: 8,
                                                                                      warmup_steps: 0}}
      mt_act_noaug: {trainer: {<<: *paper_act}}
      vil: {trainer: {<<: *paper_act}}
      cacti: {trainer: {<<: *paper_act}}
      rt1: {trainer: &paper_rt1 {lr: 1.0e-4, batch_size: 64, warmup_steps: 0}}
      bet: {trainer: {<<: *paper_rt1}}
      abl_base: {trainer: {<<: *paper_act}}
      abl_film_off: {trainer: {<<: *paper_act}}
      abl_chunk10: {trainer: {<<: *paper_act}}
      abl_chunk40: {trainer: {<<: *paper_act}}
      abl_aug0: {trainer: {<<: *paper_act}}
      abl_aug1: {trainer: {<<: *paper_act}}
      sta_flap_open_oven: {trainer: {<<: *paper_act}}
      sta_pick_bowl_table: {trainer: {<<: *paper_act}}
      sta_slide_in_bowl: {trainer: {<<: *paper_act}}
      sta_flap_close_oven: {trainer: {<<: *paper_act}}
      heat_soup_multi: {trainer: {<<: *paper_act}}
    evals:                    # every method on the paper's 10 trials a task (the default's 3 are its time budget)
      vil: &paper_all {episodes: 10}
      cacti: {<<: *paper_all}
      rt1: {<<: *paper_all}
      bet: {<<: *paper_all}
      plastic_original: {<<: *paper_all}
    plasticity_runs:
      sta_place_toast_oven: {trainer: {<<: *paper_act}}
    finetune_runs:
      mt_act_plastic: {trainer: {<<: *paper_act}}
    collect:
      demos_per_task: 200     # RoboSet(MT-ACT): 7,500 trajectories over 38 tasks
      image_size: [240, 424]
