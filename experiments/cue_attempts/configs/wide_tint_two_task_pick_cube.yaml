# #9, attempts 6 and 7 (RESULTS.md, section 2) on pick_cube, the other task they were trained on: does
# the two-task diffusion policy read the cube at the reach? (pick_cube has no scene shifts, no cue.)
#   pcd reliance experiments/cue_attempts/configs/wide_tint_two_task_pick_cube.yaml --seeds 100 --shift train
name: results_attempts_pick_cube
study: main
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [pick_cube]
policies:
  diffusion_wide_tint_mt: experiments/cue_attempts/checkpoints/diffusion_wide_tint_mt
  diffusion_wide_tint_mt12k: experiments/cue_attempts/checkpoints/diffusion_wide_tint_mt12k
subgrids:
  - {method: [base]}
episodes: 100
resources: {simulators: 2}
