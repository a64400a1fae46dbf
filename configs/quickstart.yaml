# The quickstart sweep: base vs PCD (GT masks, Telea) at two alphas, 6 paired seeds per cell.
# 18 trials; ~4 minutes on 2 cores. Re-running resumes (finished trials are skipped).
name: quickstart
store: runs/quickstart.sqlite
tasks: [pick_cube]
policies:
  ar_pick_cube: checkpoints/ar_pick_cube
grid:
  method: [base, pcd]
  alpha: [0.5, 1.0]
  annotator: [gt]
  tracker: [gt]
  inpainter: [telea]
episodes: 6
seed_base: 0
resources:
  simulators: 1
