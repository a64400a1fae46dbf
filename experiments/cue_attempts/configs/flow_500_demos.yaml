# #9, attempt 2 (RESULTS.md, section 2): the flow policy retrained on >= 497 demonstrations per task
# for 6,000 steps (experiments/cue_attempts/train_results.sh). The pre-study check first:
#   pcd reliance experiments/cue_attempts/configs/flow_500_demos.yaml --seeds 100
# then, if it passes, base vs PCD on the training scenes:
#   pcd sweep experiments/cue_attempts/configs/flow_500_demos.yaml --scale move_near    # measured so far
#   pcd sweep experiments/cue_attempts/configs/flow_500_demos.yaml
name: results_attempt2
study: main
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [pick_cube, move_near, put_on_plate]
policies:
  flow_multitask500: experiments/cue_attempts/checkpoints/flow_multitask500
subgrids:
  - {method: [base]}
  - {method: [pcd], alpha: [1.0], annotator: [gt], tracker: [gt]}
episodes: 100
resources: {simulators: 2}
scales:
  move_near: {tasks: [move_near], store: experiments/cue_attempts/results.sqlite}
