# #9, attempts 6 and 7 (RESULTS.md, section 2) on pick_cube, the other task they were trained on: does
# the two-task diffusion policy read the cube at the reach? (pick_cube has no scene shifts, no cue.)
#   pcd reliance configs/results/attempts_pick_cube.yaml --seeds 100 --shift train
name: results_attempts_pick_cube
study: main
store: results/results.sqlite
tasks: [pick_cube]
policies:
  diffusion_wide_tint_mt: checkpoints/diffusion_wide_tint_mt
  diffusion_wide_tint_mt12k: checkpoints/diffusion_wide_tint_mt12k
subgrids:
  - {method: [base]}
episodes: 100
resources: {simulators: 2}
