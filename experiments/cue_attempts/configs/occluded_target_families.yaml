# #9, attempt 11 (RESULTS.md, section 2): the place target in full colour but left out of the image in
# half of the training episodes, the marker a large beacon, right in 80% (workers/simulators/scenes.py,
# "occluded"): a policy needs the beacon when the target is hidden and has reason to read the target
# when it is shown. diffusion_multitask, flow_multitask500 and ar_multitask fine-tuned on 391 such
# move_near demos (400 seeds, 9 expert failures) beside 198 pick_cube and 198 put_on_plate demos (experiments/cue_attempts/train_cue_attempts.sh,
# ATTEMPTS= OCCLUDED=1). The check first, on the visible half with the beacon placed at random:
#   pcd reliance experiments/cue_attempts/configs/occluded_target_families.yaml --scale tuned --seeds 100 --shift beacon_cue_broken
# then base vs PCD (GT masks; the target is the green cube, so the colour detector works too) on the
# visible half with the beacon right in 80% ("beacon", the training distribution's visible episodes)
# and placed at random ("beacon_cue_broken", the shift that breaks the cue):
#   pcd sweep experiments/cue_attempts/configs/occluded_target_families.yaml --scale diffusion   (and flow, token)
# attempt 12 (the diffusion family from scratch on the same data): --scale scratch, for both; attempt 13
# (attempt 11's tuned diffusion policy, 6,000 steps more on the same data, LONGER=1): --scale longer;
# attempt 15 (the diffusion head on a ViT encoder, from scratch on the same data, VIT=1): --scale vit;
# attempt 19 (diffusion_multitask fine-tuned on scenes with the target hidden in 80%, MOSTLY_OCCLUDED=1,
# whose visible fifth are these beacon scenes): --scale mostly.
# And, for reference, the check on the policies they started from (same scenes):
#   pcd reliance experiments/cue_attempts/configs/occluded_target_families.yaml --scale reference --seeds 100 --shift beacon_cue_broken
# and base vs PCD for the one of them the check finds using object and beacon (flow_multitask500):
#   pcd sweep experiments/cue_attempts/configs/occluded_target_families.yaml --scale flow_reference
name: results_attempt11
study: main
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [move_near]
policies:
  diffusion_multitask_occluded: experiments/cue_attempts/checkpoints/diffusion_multitask_occluded
  flow_multitask500_occluded: experiments/cue_attempts/checkpoints/flow_multitask500_occluded
  ar_multitask_occluded: experiments/cue_attempts/checkpoints/ar_multitask_occluded
  diffusion_occluded: experiments/cue_attempts/checkpoints/diffusion_occluded  # attempt 12: attempt 11's data, trained from scratch
  diffusion_multitask_occluded9k: checkpoints/diffusion_multitask_occluded9k  # attempt 13: 6,000 steps more
  diffusion_vit_occluded: experiments/cue_attempts/checkpoints/diffusion_vit_occluded  # attempt 15: --encoder vit, from scratch
  diffusion_multitask_mostly_occluded: checkpoints/diffusion_multitask_mostly_occluded  # attempt 19
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask500: experiments/cue_attempts/checkpoints/flow_multitask500
  ar_multitask: checkpoints/ar_multitask
subgrids:
  - {method: [base], shift: [beacon, beacon_cue_broken]}
  - {method: [pcd], alpha: [1.0], annotator: [gt], tracker: [gt], shift: [beacon, beacon_cue_broken]}
episodes: 100
resources: {simulators: 2}
scales:
  tuned: {policies: [diffusion_multitask_occluded, flow_multitask500_occluded, ar_multitask_occluded], store: experiments/cue_attempts/results.sqlite}
  flow_reference: {policies: [flow_multitask500], store: experiments/cue_attempts/results.sqlite}  # the check finds it using both already
  reference: {policies: [diffusion_multitask, flow_multitask500, ar_multitask], subgrids: [0], store: experiments/cue_attempts/results.sqlite}
  diffusion: {policies: [diffusion_multitask_occluded], store: experiments/cue_attempts/results.sqlite}
  flow: {policies: [flow_multitask500_occluded], store: experiments/cue_attempts/results.sqlite}
  token: {policies: [ar_multitask_occluded], store: experiments/cue_attempts/results.sqlite}
  scratch: {policies: [diffusion_occluded], store: experiments/cue_attempts/results.sqlite}  # attempt 12 (ATTEMPTS= SCRATCH=1)
  longer: {policies: [diffusion_multitask_occluded9k], store: experiments/cue_attempts/results.sqlite}  # attempt 13 (ATTEMPTS= LONGER=1)
  vit: {policies: [diffusion_vit_occluded], store: experiments/cue_attempts/results.sqlite}  # attempt 15 (ATTEMPTS= VIT=1)
  mostly: {policies: [diffusion_multitask_mostly_occluded], store: experiments/cue_attempts/results.sqlite}  # attempt 19 (ATTEMPTS= MOSTLY_OCCLUDED=1)
