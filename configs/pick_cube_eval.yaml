# The shipped policy's measured success: base vs PCD (GT masks, Telea) at alpha 0.5 and 1.0,
# 50 paired seeds per cell (150 episodes, ~8 minutes on 2 cores). Numbers are in BENCHMARKS.md.
name: pick_cube_eval
store: runs/pick_cube_eval.sqlite
tasks: [pick_cube]
policies:
  ar_pick_cube: checkpoints/ar_pick_cube
grid:
  method: [base, pcd]
  alpha: [0.5, 1.0]
  annotator: [gt]
  tracker: [gt]
  inpainter: [telea]
episodes: 50
seed_base: 0
