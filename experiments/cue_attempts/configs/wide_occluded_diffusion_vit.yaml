# #9, attempt 14 (RESULTS.md, section 2): attempt 11's occluded scenes (the place target left out of the
# image in half of the training episodes, the marker a large beacon, right in 80%) in the wide layout
# (workers/simulators/scenes.py, "wide_occluded"), where no layout prior tells the policy where to carry
# the cube, so a hidden target leaves only the beacon. diffusion_multitask fine-tuned on 400 seeds of
# them beside attempt 11's 200 + 200 demos of pick_cube and put_on_plate (experiments/cue_attempts/train_cue_attempts.sh,
# ATTEMPTS= WIDE_OCCLUDED=1). The check, on the visible half with the beacon placed at random:
#   pcd reliance experiments/cue_attempts/configs/wide_occluded_diffusion_vit.yaml --scale tuned --seeds 100 --shift wide_beacon_cue_broken
# (--scale reference: the policy it started from, on the same scenes), then base vs PCD (GT masks) on the
# visible half with the beacon right in 80% and placed at random:
#   pcd sweep experiments/cue_attempts/configs/wide_occluded_diffusion_vit.yaml --scale tuned
# Attempts 16 and 17 (ATTEMPTS= VIT_WIDE=1): the ViT-encoder diffusion policy of attempt 15 fine-tuned on
# these scenes (--scale vit_tuned), and the same architecture trained on them from fresh weights
# (--scale vit_scratch); attempt 18 (ATTEMPTS= VIT_WIDE_MORE=1), attempt 17's recipe on 1,200 seeds of
# these scenes (--scale vit_more); the check as above with the scale named.
name: results_attempt14
study: main
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [move_near]
policies:
  diffusion_multitask_wide_occluded: experiments/cue_attempts/checkpoints/diffusion_multitask_wide_occluded
  diffusion_multitask: checkpoints/diffusion_multitask
  diffusion_vit_occluded_wide_occluded: experiments/cue_attempts/checkpoints/diffusion_vit_occluded_wide_occluded  # attempt 16
  diffusion_vit_wide_occluded: experiments/cue_attempts/checkpoints/diffusion_vit_wide_occluded  # attempt 17
  diffusion_vit_wide_occluded1200: experiments/cue_attempts/checkpoints/diffusion_vit_wide_occluded1200  # attempt 18: 1,200 seeds
subgrids:
  - {method: [base], shift: [wide_beacon, wide_beacon_cue_broken]}
  - {method: [pcd], alpha: [1.0], annotator: [gt], tracker: [gt], shift: [wide_beacon, wide_beacon_cue_broken]}
episodes: 100
resources: {simulators: 2}
scales:
  tuned: {policies: [diffusion_multitask_wide_occluded], store: experiments/cue_attempts/results.sqlite}
  reference: {policies: [diffusion_multitask], subgrids: [0], store: experiments/cue_attempts/results.sqlite}
  vit_tuned: {policies: [diffusion_vit_occluded_wide_occluded], store: experiments/cue_attempts/results.sqlite}  # attempt 16
  vit_scratch: {policies: [diffusion_vit_wide_occluded], store: experiments/cue_attempts/results.sqlite}  # attempt 17
  vit_more: {policies: [diffusion_vit_wide_occluded1200], store: experiments/cue_attempts/results.sqlite}  # attempt 18
