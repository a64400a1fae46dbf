# #9, attempt 3 (RESULTS.md, section 2): the diffusion policy trained on move_near scenes with a decoy
# (experiments/cue_attempts/train_cue_attempts.sh), where only the marker tells the two green cubes apart. The check first:
#   pcd reliance experiments/cue_attempts/configs/decoy_diffusion.yaml --seeds 100 --shift decoy_cue_broken
# then base vs PCD (GT masks; the decoy is never masked) on its training scenes and with the cue broken:
#   pcd sweep experiments/cue_attempts/configs/decoy_diffusion.yaml
name: results_attempt3
study: main
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [move_near]
policies:
  diffusion_decoy: experiments/cue_attempts/checkpoints/diffusion_decoy
subgrids:
  - {method: [base], shift: [decoy, decoy_cue_broken]}
  - {method: [pcd], alpha: [1.0], annotator: [gt], tracker: [gt], shift: [decoy, decoy_cue_broken]}
episodes: 100
resources: {simulators: 2}
