# Study 8, distractors: none (the training scenes), a few, many.
name: study_distractors
study: distractors
store: runs/studies.sqlite
tasks: [move_near, put_on_plate]
policies:
  ar_multitask: checkpoints/ar_multitask
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask: checkpoints/flow_multitask
grid: {method: [base, pcd], alpha: [1.0], shift: [train, distractors_few, distractors_many]}
episodes: 100
resources: {simulators: 2}
tracking: {wandb: auto}
scales:
  smoke: {episodes: 1, max_steps: 15, tasks: [move_near], policies: [ar_multitask]}
