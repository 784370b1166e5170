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

profiles:
  smoke:
    collect:
      tasks: [slide_open_drawer_l2r, pick_butter_drawer, flap_open_oven]
      demos_per_task: 2
      scenes: [1, 2]
      image_size: [40, 72]
  default: {}
  paper:
    collect:
      demos_per_task: 200     # RoboSet(MT-ACT): 7,500 trajectories over 38 tasks
      image_size: [240, 424]
