# #9, attempt 7 (RESULTS.md, section 2): attempt 6's data and policy, trained 12,000 steps instead of 4,000:
# wide tint move_near scenes (the target in any direction, the table tint right in 80%) beside pick_cube
# (experiments/cue_attempts/train_cue_attempts.sh, ATTEMPTS= LONG=1, after attempt 6). The check first:
#   pcd reliance experiments/cue_attempts/configs/wide_tint_two_task_12k.yaml --seeds 100 --shift wide_tint_cue_broken
# then base vs PCD (GT masks; the table is never masked, so p_masked still sees the tint) on its
# training scenes and with the cue broken:
#   pcd sweep experiments/cue_attempts/configs/wide_tint_two_task_12k.yaml
name: results_attempt7
study: main
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [move_near]
policies:
  diffusion_wide_tint_mt12k: experiments/cue_attempts/checkpoints/diffusion_wide_tint_mt12k
subgrids:
  - {method: [base], shift: [wide_tint, wide_tint_cue_broken]}
  - {method: [pcd], alpha: [0.2, 1.0], annotator: [gt], tracker: [gt], shift: [wide_tint, wide_tint_cue_broken]}
episodes: 100
resources: {simulators: 2}
scales:
  base: {subgrids: [0], shifts: [wide_tint], store: experiments/cue_attempts/results.sqlite}  # does it solve its own scenes?
  cue_broken: {shifts: [wide_tint_cue_broken], store: experiments/cue_attempts/results.sqlite}  # base and PCD where the tint is random
