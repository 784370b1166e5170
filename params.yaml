# The whole study's sizes and switches. `scale` picks a profile (below) merged over these
# sections: smoke (minutes, used by the tests), default (a 2-core CPU, committed results),
# paper (the paper's hyper-parameters, for a GPU). Switch with `dvc exp run -S scale=smoke`.
scale: default
seed: 0

collect:
  out: data/roboset_sim
  tasks: [train]            # every training task (38); or a list of task names
  demos_per_task: 24        # Pick / Place tasks get 1.5x (about 40% of trajectories)
  scenes: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
  image_size: [72, 128]     # RoboSet's 240x424 aspect; sides divisible by 8 train 4x faster
  depth: true
  workers: 0                # 0 = all cores

dataset_report:
  out: results/dataset
  sample_tasks: [pick_butter_drawer, flap_open_oven]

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
    dim_feedforward: 1024     # paper: 3200
    n_heads: 8
    n_encoder_layers: 2       # paper: 4
    n_decoder_layers: 3       # paper: 7
    n_vae_encoder_layers: 2
    dropout: 0.1
    temporal_agg_k: 0.01

# One trainer for every policy (training/trainer.py: TrainerConfig documents each field).
trainer:
  epochs: 1000
  batch_size: 8               # paper table: 8
  lr: 1.0e-4                  # paper: 1e-5 for 2000 epochs; a 40-minute CPU budget needs more
  weight_decay: 1.0e-4
  lr_schedule: cosine
  warmup_steps: 200
  grad_clip_norm: 10.0
  time_budget_min: 40         # issue: MT-ACT trains within 40 minutes on the 2-core machine
  num_threads: 1              # one thread per process: two busy processes on 2 cores thrash otherwise
  eval_every_epochs: 1
  log_every_steps: 50
  seed: 0
  progress: false

training_data:
  kind: roboset
  val_fraction: 0.1
  cache_dir: data/cache       # norm_stats.json + instruction embeddings, beside (not inside) the data

# Training runs (the DVC train stages): a policy of `policies` plus overrides.
runs:
  mt_act: {policy: mt_act}

# Rollouts (evaluation/config.py: EvalConfig documents each field).
evaluation:
  levels: [L1, L2, L3, L4]   # L3: the held-out tasks, L4: the unseen kitchen's 3 tasks
  episodes: 10                # paper: 10 trials per task
  workers: 0                  # 0 = all cores
  videos_per_level: 2

profiles:
  smoke:
    collect:
      tasks: [slide_open_drawer_l2r, pick_butter_drawer, flap_open_oven]
      demos_per_task: 2
      scenes: [1, 2]
      image_size: [40, 72]
    policies:
      mt_act: {image_hw: [40, 72], backbone_widths: [8, 8, 16, 16], dim_model: 32, dim_feedforward: 64,
               n_heads: 2, n_encoder_layers: 1, n_decoder_layers: 1, n_vae_encoder_layers: 1}
    trainer: {max_steps: 10, time_budget_min: 2, warmup_steps: 0}
    evaluation:
      levels: [L1]
      episodes: 1
      tasks: [slide_open_drawer_l2r, pick_butter_drawer, flap_open_oven]
      videos_per_level: 1
  default: {}
  paper:
    policies:
      mt_act: {image_hw: [240, 424], backbone_widths: [64, 128, 256, 512], dim_model: 512,
               dim_feedforward: 3200, n_encoder_layers: 4, n_decoder_layers: 7, n_vae_encoder_layers: 4}
    trainer: {epochs: 2000, lr: 1.0e-5, time_budget_min: null, num_threads: null, device: auto}
    collect:
      demos_per_task: 200     # RoboSet(MT-ACT): 7,500 trajectories over 38 tasks
      image_size: [240, 424]
