# Study 7, two-object masking strategies on move_near (A = the cube to move, B = the target cube):
# mask A, mask B, A then B (switching when the grasp closes), A and B together.
name: study_multi_object
study: multi_object
store: runs/studies.sqlite
tasks: [move_near]
policies:
  ar_multitask: checkpoints/ar_multitask
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask: checkpoints/flow_multitask
subgrids:
  - {method: [base]}
  - {method: [pcd], alpha: [1.0], strategy: [first, second, first_then_second, all]}
episodes: 100
resources: {simulators: 2}
tracking: {wandb: auto}
scales:
  smoke: {episodes: 1, max_steps: 15, policies: [ar_multitask]}
