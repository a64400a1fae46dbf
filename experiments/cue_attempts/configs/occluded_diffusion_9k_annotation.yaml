# #9, the main comparison's annotation cells on attempt 13's diffusion policy (RESULTS.md, sections 2
# and 3): the diffusion policy the check finds using the target and the beacon three steps into the carry
# with the gripper's position held fixed, base vs PCD (alpha 1) with point, box and colour-detector
# annotation tracked by OpenCV, on the visible half of attempt 11's scenes with the beacon right in 80%
# ("beacon") and placed at random ("beacon_cue_broken"), 100 paired episodes per cell. The base cells
# are occluded_target_families.yaml --scale longer's trials (same ids, run once); its GT-mask cells are there too.
#   pcd sweep experiments/cue_attempts/configs/occluded_diffusion_9k_annotation.yaml
name: results_attempt13_annotation
study: main
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [move_near]
policies:
  diffusion_multitask_occluded9k: checkpoints/diffusion_multitask_occluded9k  # attempt 13
subgrids:
  - {method: [base], shift: [beacon, beacon_cue_broken]}
  - {method: [pcd], alpha: [1.0], annotator: [point, box, color_detector], tracker: [opencv],
     shift: [beacon, beacon_cue_broken]}
episodes: 100
resources: {simulators: 2}
