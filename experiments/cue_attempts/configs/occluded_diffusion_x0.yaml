# #9, attempt 20 (RESULTS.md, section 2): attempt 12's run (the diffusion family from fresh weights on
# attempt 11's data, 4,000 steps) with the denoiser predicting the clean action chunk instead of the noise
# (`pcd train --prediction sample`; experiments/cue_attempts/train_cue_attempts.sh, ATTEMPTS= SAMPLE=1). The check, on
# the visible half of attempt 11's scenes with the beacon at random, at the carry's first frame and three
# steps in, with and without the gripper's position held fixed:
#   pcd reliance experiments/cue_attempts/configs/occluded_diffusion_x0.yaml --seeds 100 --shift beacon_cue_broken
#   pcd reliance experiments/cue_attempts/configs/occluded_diffusion_x0.yaml --seeds 100 --shift beacon_cue_broken --carry-step 30 --control tcp
# and base vs PCD (GT masks) on the beacon scenes:
#   pcd sweep experiments/cue_attempts/configs/occluded_diffusion_x0.yaml
name: results_attempt20
study: main
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [move_near]
policies:
  diffusion_occluded_x0: experiments/cue_attempts/checkpoints/diffusion_occluded_x0  # attempt 20
  diffusion_occluded: experiments/cue_attempts/checkpoints/diffusion_occluded  # attempt 12: the same run, epsilon target
subgrids:
  - {method: [base], shift: [beacon, beacon_cue_broken]}
  - {method: [pcd], alpha: [1.0], annotator: [gt], tracker: [gt], shift: [beacon, beacon_cue_broken]}
episodes: 100
resources: {simulators: 2}
scales:
  sample: {policies: [diffusion_occluded_x0], store: experiments/cue_attempts/results.sqlite}
