# The base success of each shipped multi-task policy on every scene shift of the tabletop tasks.
name: families_shifts
store: runs/families.sqlite
tasks: [move_near, put_on_plate]
policies:
  ar_multitask: checkpoints/ar_multitask
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask: checkpoints/flow_multitask
grid:
  method: [base]
  shift: [cue_broken, dim, bright, table_color, table_texture, distractors_few, distractors_many, spatial_unseen, camera]
episodes: 4
resources: {simulators: 2}
scales:
  smoke: {episodes: 1}
