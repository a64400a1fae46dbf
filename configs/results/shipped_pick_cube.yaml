# #9: pick_cube (no scene shifts, no cue): the reach probe of the reliance check only.
#   pcd reliance configs/results/shipped_pick_cube.yaml --seeds 100
name: results_shipped_pick_cube
study: main
store: runs/results.sqlite
tasks: [pick_cube]
policies:
  ar_multitask: checkpoints/ar_multitask
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask: checkpoints/flow_multitask
  ar_pick_cube: checkpoints/ar_pick_cube
  diffusion_pick_cube: checkpoints/diffusion_pick_cube
grid: {method: [base]}
episodes: 100
resources: {simulators: 2}
