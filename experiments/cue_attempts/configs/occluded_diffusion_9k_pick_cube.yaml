# #9, the main comparison on attempt 13's diffusion policy beyond move_near's beacon scenes (RESULTS.md,
# section 3): the policy is multi-task (attempt 11's occluded move_near demos beside pick_cube and
# put_on_plate ones, 6,000 steps more: experiments/cue_attempts/train_cue_attempts.sh, ATTEMPTS= LONGER=1), so it runs
# the other two tasks of the main study on their own scenes, base vs PCD (alpha 1) with GT masks and
# with point, box and colour-detector annotation tracked by OpenCV, 100 paired episodes per cell.
# This file: pick_cube on ManiSkill's stock scene (500 episodes); occluded_diffusion_9k_put_on_plate.yaml:
# put_on_plate. The check first (pick_cube is probed at step 0, reaching for the cube):
#   pcd reliance experiments/cue_attempts/configs/occluded_diffusion_9k_pick_cube.yaml --seeds 100
#   pcd sweep experiments/cue_attempts/configs/occluded_diffusion_9k_pick_cube.yaml
name: results_attempt13_pick_cube
study: main
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [pick_cube]
policies:
  diffusion_multitask_occluded9k: checkpoints/diffusion_multitask_occluded9k  # attempt 13
subgrids:
  - {method: [base]}
  - {method: [pcd], alpha: [1.0], annotator: [gt], tracker: [gt]}
  - {method: [pcd], alpha: [1.0], annotator: [point, box, color_detector], tracker: [opencv]}
episodes: 100
resources: {simulators: 2}
