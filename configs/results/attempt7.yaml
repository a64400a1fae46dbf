# #9, attempt 7 (RESULTS.md, section 2): attempt 6's data and policy, trained 12,000 steps instead of 4,000:
# wide tint move_near scenes (the target in any direction, the table tint right in 80%) beside pick_cube
# (scripts/train_cue_attempts.sh, ATTEMPTS= LONG=1, after attempt 6). The check first:
#   pcd reliance configs/results/attempt7.yaml --seeds 100 --shift wide_tint_cue_broken
# then base vs PCD (GT masks; the table is never masked, so p_masked still sees the tint) on its
# training scenes and with the cue broken:
#   pcd sweep configs/results/attempt7.yaml
name: results_attempt7
study: main
store: results/results.sqlite
tasks: [move_near]
policies:
  diffusion_wide_tint_mt12k: checkpoints/diffusion_wide_tint_mt12k
subgrids:
  - {method: [base], shift: [wide_tint, wide_tint_cue_broken]}
  - {method: [pcd], alpha: [0.2, 1.0], annotator: [gt], tracker: [gt], shift: [wide_tint, wide_tint_cue_broken]}
episodes: 100
resources: {simulators: 2}
scales:
  base: {subgrids: [0], shifts: [wide_tint], store: results/results.sqlite}  # does it solve its own scenes?
  cue_broken: {shifts: [wide_tint_cue_broken], store: results/results.sqlite}  # base and PCD where the tint is random
