# #9, attempt 6 (RESULTS.md, section 2): attempt 5's 500 wide tint move_near scenes with pick_cube's 500
# beside them in one two-task diffusion policy (the target in any direction, the table tint right in 80%)
# (experiments/cue_attempts/train_cue_attempts.sh, ATTEMPTS= MULTITASK=1, after attempt 5). The check first:
#   pcd reliance experiments/cue_attempts/configs/wide_tint_two_task.yaml --seeds 100 --shift wide_tint_cue_broken
# then base vs PCD (GT masks; the table is never masked, so p_masked still sees the tint) on its
# training scenes and with the cue broken:
#   pcd sweep experiments/cue_attempts/configs/wide_tint_two_task.yaml
name: results_attempt6
study: main
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [move_near]
policies:
  diffusion_wide_tint_mt: experiments/cue_attempts/checkpoints/diffusion_wide_tint_mt
subgrids:
  - {method: [base], shift: [wide_tint, wide_tint_cue_broken]}
  - {method: [pcd], alpha: [0.2, 1.0], annotator: [gt], tracker: [gt], shift: [wide_tint, wide_tint_cue_broken]}
episodes: 100
resources: {simulators: 2}
scales:
  base: {subgrids: [0], shifts: [wide_tint], store: experiments/cue_attempts/results.sqlite}  # does it solve its own scenes?
