# #9: pick_cube (no scene shifts, no cue) for the main comparison; same store as main.yaml.
#   pcd reliance experiments/cue_attempts/configs/multitask_pick_cube.yaml --seeds 100
#   pcd sweep experiments/cue_attempts/configs/multitask_pick_cube.yaml --scale diffusion
#   pcd sweep experiments/cue_attempts/configs/multitask_pick_cube.yaml --scale families  # the three multi-task families, every method
#     (or one family at a time: --scale diffusion, --scale token, --scale flow)
name: results_main_pick_cube
study: main
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [pick_cube]
policies:
  ar_multitask: checkpoints/ar_multitask
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask: checkpoints/flow_multitask
  ar_pick_cube: checkpoints/ar_pick_cube
  diffusion_pick_cube: checkpoints/diffusion_pick_cube
subgrids:
  - {method: [base]}
  - {method: [pcd], alpha: [1.0], annotator: [gt], tracker: [gt]}
  - {method: [pcd], alpha: [1.0], annotator: [point, box, color_detector], tracker: [opencv]}
episodes: 100
resources: {simulators: 2}
scales:
  diffusion_gt: {policies: [diffusion_multitask], subgrids: [0, 1], store: experiments/cue_attempts/results.sqlite}
  diffusion: {policies: [diffusion_multitask], store: experiments/cue_attempts/results.sqlite}
  families: {policies: [ar_multitask, diffusion_multitask, flow_multitask], store: experiments/cue_attempts/results.sqlite}
  token: {policies: [ar_multitask], store: experiments/cue_attempts/results.sqlite}
  flow: {policies: [flow_multitask], store: experiments/cue_attempts/results.sqlite}
