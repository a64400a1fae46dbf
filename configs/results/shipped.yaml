# #9: the shipped multi-task policies on the three tasks they were trained on. Pre-study check first:
#   pcd reliance configs/results/shipped.yaml --seeds 100
# then the closed-loop comparison (resumable: rerun the same command after an interruption):
#   pcd sweep configs/results/shipped.yaml --scale diffusion_gt
name: results_shipped
study: main
store: runs/results.sqlite
tasks: [move_near, put_on_plate]
policies:
  ar_multitask: checkpoints/ar_multitask
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask: checkpoints/flow_multitask
subgrids:
  - {method: [base], shift: [train, cue_broken]}
  - {method: [pcd], alpha: [1.0], annotator: [gt], tracker: [gt], shift: [train, cue_broken]}
  - {method: [pcd], alpha: [1.0], annotator: [point, box, color_detector], tracker: [opencv], shift: [train, cue_broken]}
episodes: 100
resources: {simulators: 2}
scales:
  diffusion_gt: {policies: [diffusion_multitask], store: runs/results.sqlite}
