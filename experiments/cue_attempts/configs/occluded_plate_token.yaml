# #9, attempt 21 (RESULTS.md, section 2): the token family on put_on_plate, the one task where its
# shipped policy reads the target (the plate). Attempt 11's recipe moved there: the plate left out of the
# image in half of the training episodes, the marker a large beacon, right in 80% (scenes.py,
# "occluded"); ar_multitask fine-tuned 3,000 steps at lr 5e-4 on 400 such put_on_plate seeds (330 demos:
# 70 expert failures) beside 198 pick_cube demos (experiments/cue_attempts/train_cue_attempts.sh, ATTEMPTS= TOKEN_PLATE=1). The check first, on the
# visible half with the beacon placed at random, under each setting of section 2:
#   pcd reliance experiments/cue_attempts/configs/occluded_plate_token.yaml --seeds 100 --shift beacon_cue_broken
#   pcd reliance experiments/cue_attempts/configs/occluded_plate_token.yaml --seeds 100 --shift beacon_cue_broken --carry-step 27-30 --control tcp
# (and --carry-step 30, --control tcp, 27-30 alone; the shipped policy beside it: --scale reference),
# then base vs PCD (GT masks) on the visible half with the beacon right in 80% ("beacon") and placed at
# random ("beacon_cue_broken"):
#   pcd sweep experiments/cue_attempts/configs/occluded_plate_token.yaml --scale token
# and with point, box and colour-detector annotation tracked by OpenCV (the GT cells' base, run once):
#   pcd sweep experiments/cue_attempts/configs/occluded_plate_token.yaml --scale token_annotation
# and the shipped policy on the same scenes, base vs PCD (GT masks):
#   pcd sweep experiments/cue_attempts/configs/occluded_plate_token.yaml --scale reference
name: results_attempt21
study: main
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [put_on_plate]
policies:
  ar_multitask_plate_occluded: experiments/cue_attempts/checkpoints/ar_multitask_plate_occluded  # attempt 21
  ar_multitask: checkpoints/ar_multitask  # the policy it started from
subgrids:
  - {method: [base], shift: [beacon, beacon_cue_broken]}
  - {method: [pcd], alpha: [1.0], annotator: [gt], tracker: [gt], shift: [beacon, beacon_cue_broken]}
  - {method: [pcd], alpha: [1.0], annotator: [point, box, color_detector], tracker: [opencv],
     shift: [beacon, beacon_cue_broken]}
episodes: 100
resources: {simulators: 2}
scales:
  token: {policies: [ar_multitask_plate_occluded], subgrids: [0, 1], store: experiments/cue_attempts/results.sqlite}
  token_annotation: {policies: [ar_multitask_plate_occluded], subgrids: [0, 2], store: experiments/cue_attempts/results.sqlite}
  reference: {policies: [ar_multitask], subgrids: [0, 1], store: experiments/cue_attempts/results.sqlite}
