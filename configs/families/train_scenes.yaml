# The base success of each shipped multi-task policy on its training scenes (no masking).
name: families_train
store: runs/families.sqlite
tasks: [pick_cube, move_near, put_on_plate]
policies:
  ar_multitask: checkpoints/ar_multitask
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask: checkpoints/flow_multitask
grid: {method: [base]}
episodes: 10
resources: {simulators: 2}
scales:
  smoke: {episodes: 1}
