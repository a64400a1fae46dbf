# Study 5, CFG (masked image as the unconditional) vs PCD, and CFG's starting step k.
# Sample-based families only (CFG needs the denoiser).
name: study_cfg
study: cfg
store: runs/studies.sqlite
tasks: [pick_cube]
policies:
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask: checkpoints/flow_multitask
subgrids:
  - {method: [base]}
  - {method: [pcd], alpha: [1.0]}
  - {method: [cfg], cfg_weight: [1.5], cfg_start: [0, 2, 4, 8]}
episodes: 100
resources: {simulators: 2}
tracking: {wandb: auto}
scales:
  smoke: {episodes: 1, max_steps: 15, policies: [diffusion_multitask]}
