# The multi-view study: base vs PCD for a policy that sees the base camera only and one that sees the
# base and the wrist camera (panda_wristcam), on move_near_wrist. PCD masks every view the policy sees.
# Policies: scripts/train_multiview.sh.
name: study_multiview
study: multiview
store: runs/studies.sqlite
tasks: [move_near_wrist]
policies:
  ar_wrist_single: checkpoints/ar_wrist_single
  ar_wrist_multi: checkpoints/ar_wrist_multi
grid: {method: [base, pcd], alpha: [1.0]}
episodes: 100
resources: {simulators: 2}
tracking: {wandb: auto}
scales:
  smoke: {episodes: 1, max_steps: 15}
  # the table in BENCHMARKS.md (paired seeds; the full 100 is the study proper)
  measured: {episodes: 10, store: runs/study_multiview.sqlite}
