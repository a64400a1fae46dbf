# Study 9, shift factors vs the training scenes: spatial (unseen object positions), brightness,
# distractors, table texture.
name: study_shifts
study: shifts
store: runs/studies.sqlite
tasks: [move_near, put_on_plate]
policies:
  ar_multitask: checkpoints/ar_multitask
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask: checkpoints/flow_multitask
grid: {method: [base, pcd], alpha: [1.0], shift: [train, spatial_unseen, bright, dim, distractors_many, table_texture]}
episodes: 100
resources: {simulators: 2}
tracking: {wandb: auto}
scales:
  smoke: {episodes: 1, max_steps: 15, tasks: [move_near], policies: [ar_multitask], shifts: [train, dim, distractors_many]}
