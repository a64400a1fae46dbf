# #9, the main comparison on attempt 13's diffusion policy beyond move_near's beacon scenes (RESULTS.md,
# section 3): the policy is multi-task (attempt 11's occluded move_near demos beside pick_cube and
# put_on_plate ones, 6,000 steps more: experiments/cue_attempts/train_cue_attempts.sh, ATTEMPTS= LONGER=1), so it runs
# the other two tasks of the main study on their own scenes, base vs PCD (alpha 1) with GT masks and
# with point, box and colour-detector annotation tracked by OpenCV, 100 paired episodes per cell.
# This file: put_on_plate on its training scenes and with the marker cue broken (1,000 episodes);
# occluded_diffusion_9k_pick_cube.yaml: pick_cube on ManiSkill's stock scene (500). The check first:
#   pcd reliance experiments/cue_attempts/configs/occluded_diffusion_9k_put_on_plate.yaml --seeds 100 --carry-step 30 --control tcp
#   pcd sweep experiments/cue_attempts/configs/occluded_diffusion_9k_put_on_plate.yaml
name: results_attempt13_put_on_plate
study: main
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [put_on_plate]
policies:
  diffusion_multitask_occluded9k: checkpoints/diffusion_multitask_occluded9k  # attempt 13
subgrids:
  - {method: [base], shift: [train, cue_broken]}
  - {method: [pcd], alpha: [1.0], annotator: [gt], tracker: [gt], shift: [train, cue_broken]}
  - {method: [pcd], alpha: [1.0], annotator: [point, box, color_detector], tracker: [opencv],
     shift: [train, cue_broken]}
episodes: 100
resources: {simulators: 2}
