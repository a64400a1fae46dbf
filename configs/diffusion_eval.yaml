# The shipped diffusion policy: base vs PCD (KDE-PM, GT masks, Telea) vs the CFG baseline
# (masked image as the unconditional), 30 paired seeds per cell. Numbers are in BENCHMARKS.md.
name: diffusion_eval
store: runs/diffusion_eval.sqlite
tasks: [pick_cube]
policies:
  diffusion_pick_cube: checkpoints/diffusion_pick_cube
subgrids:
  - {method: [base, pcd], alpha: [0.5, 1.0], num_samples: [24]}
  - {method: [cfg], cfg_weight: [1.5], cfg_start: [0, 4], num_samples: [24]}
episodes: 30
seed_base: 0
