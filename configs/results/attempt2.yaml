# #9, attempt 2 (RESULTS.md, section 2): the flow policy retrained on >= 497 demonstrations per task
# for 6,000 steps (scripts/train_results.sh). The pre-study check first:
#   pcd reliance configs/results/attempt2.yaml --seeds 100
# then, if it passes, base vs PCD on the training scenes:
#   pcd sweep configs/results/attempt2.yaml --scale move_near    # measured so far
#   pcd sweep configs/results/attempt2.yaml
name: results_attempt2
study: main
store: results/results.sqlite
tasks: [pick_cube, move_near, put_on_plate]
policies:
  flow_multitask500: checkpoints/flow_multitask500
subgrids:
  - {method: [base]}
  - {method: [pcd], alpha: [1.0], annotator: [gt], tracker: [gt]}
episodes: 100
resources: {simulators: 2}
scales:
  move_near: {tasks: [move_near], store: results/results.sqlite}
