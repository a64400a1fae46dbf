# Study 2, the alpha ablation per family (GT masks, Telea). alpha 0 is the base policy through PCD's path.
# Full: pcd sweep configs/studies/alpha.yaml   Smoke: --scale smoke   BENCHMARKS.md's table: --scale ar_pick_cube
name: study_alpha
study: alpha
store: runs/studies.sqlite
tasks: [pick_cube]
policies:
  ar_pick_cube: checkpoints/ar_pick_cube
  ar_multitask: checkpoints/ar_multitask
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask: checkpoints/flow_multitask
subgrids:
  - {method: [base]}
  - {method: [pcd], alpha: [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]}
episodes: 100
resources: {simulators: 2}
tracking: {wandb: auto}
scales:
  smoke: {episodes: 1, max_steps: 15, policies: [ar_multitask]}
  # the study table in BENCHMARKS.md: the shipped pick-cube token policy, 20 paired seeds per cell
  ar_pick_cube: {episodes: 20, policies: [ar_pick_cube], store: runs/study_alpha_ar_pick_cube.sqlite}
