# #9, the alpha ablation on attempt 13's diffusion policy (RESULTS.md, sections 2 and 5): the diffusion
# policy the check finds using the target and the beacon three steps into the carry (`pcd reliance
# experiments/cue_attempts/configs/occluded_target_families.yaml --scale longer --seeds 100 --shift beacon_cue_broken --carry-step 30`),
# base vs PCD with GT masks at alpha 0.2, 0.5 and 1 on the visible half of attempt 11's scenes with the
# beacon right in 80% ("beacon") and placed at random ("beacon_cue_broken"), 100 paired episodes per cell.
# Base and alpha = 1 are occluded_target_families.yaml --scale longer's trials (same ids, run once):
#   pcd sweep experiments/cue_attempts/configs/occluded_diffusion_9k_alpha.yaml
# alpha = 0.2 on the beacon-random scenes came out 92% against the base's 84% (p = 0.057);
# occluded_diffusion_9k_alpha_replicate.yaml runs that pair of cells on 100 more seeds.
name: results_attempt13_alpha
study: alpha
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [move_near]
policies:
  diffusion_multitask_occluded9k: checkpoints/diffusion_multitask_occluded9k
subgrids:
  - {method: [base], shift: [beacon, beacon_cue_broken]}
  - {method: [pcd], alpha: [0.2, 0.5, 1.0], annotator: [gt], tracker: [gt], shift: [beacon, beacon_cue_broken]}
episodes: 100
resources: {simulators: 2}
