# #9, attempt 4 (RESULTS.md, section 2): the diffusion policy trained on move_near scenes whose table
# colour encodes the target position (experiments/cue_attempts/train_cue_attempts.sh, ATTEMPTS=tint). The check first:
#   pcd reliance experiments/cue_attempts/configs/tint_diffusion.yaml --seeds 100 --shift tint_cue_broken
# then base vs PCD (GT masks; the table is never masked) on its training scenes and with the cue broken:
#   pcd sweep experiments/cue_attempts/configs/tint_diffusion.yaml
name: results_attempt4
study: main
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [move_near]
policies:
  diffusion_tint: experiments/cue_attempts/checkpoints/diffusion_tint
subgrids:
  - {method: [base], shift: [tint, tint_cue_broken]}
  - {method: [pcd], alpha: [1.0], annotator: [gt], tracker: [gt], shift: [tint, tint_cue_broken]}
episodes: 100
resources: {simulators: 2}
