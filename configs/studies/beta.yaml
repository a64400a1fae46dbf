# Study 6, beta-masking: leave out a share beta of the object mask before inpainting.
name: study_beta
study: beta
store: runs/studies.sqlite
tasks: [pick_cube]
policies:
  ar_multitask: checkpoints/ar_multitask
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask: checkpoints/flow_multitask
subgrids:
  - {method: [base]}
  - {method: [pcd], alpha: [1.0], beta: [0.0, 0.2, 0.4, 0.6]}
episodes: 100
resources: {simulators: 2}
tracking: {wandb: auto}
scales:
  smoke: {episodes: 1, max_steps: 15, policies: [ar_multitask]}
