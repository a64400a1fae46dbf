# #9, attempt 4 (RESULTS.md, section 2): the diffusion policy trained on move_near scenes whose table
# colour encodes the target position (scripts/train_cue_attempts.sh, ATTEMPTS=tint). The check first:
#   pcd reliance configs/results/attempt4.yaml --seeds 100 --shift tint_cue_broken
# then base vs PCD (GT masks; the table is never masked) on its training scenes and with the cue broken:
#   pcd sweep configs/results/attempt4.yaml
name: results_attempt4
study: main
store: results/results.sqlite
tasks: [move_near]
policies:
  diffusion_tint: checkpoints/diffusion_tint
subgrids:
  - {method: [base], shift: [tint, tint_cue_broken]}
  - {method: [pcd], alpha: [1.0], annotator: [gt], tracker: [gt], shift: [tint, tint_cue_broken]}
episodes: 100
resources: {simulators: 2}
