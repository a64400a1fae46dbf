# Study 3, first-frame annotation: ground truth, a clicked point, a box, the colour detector.
# Grounding DINO joins with a user's local weights: annotator [..., grounding_dino] and
# masker_options: {grounding_dino: {grounding_dino_path: /models/grounding-dino-tiny}}.
name: study_detectors
study: detectors
store: runs/studies.sqlite
tasks: [pick_cube, put_on_plate]
policies:
  ar_multitask: checkpoints/ar_multitask
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask: checkpoints/flow_multitask
subgrids:
  - {method: [base]}
  - {method: [pcd], alpha: [1.0], annotator: [gt], tracker: [gt]}
  - {method: [pcd], alpha: [1.0], annotator: [point, box, color_detector], tracker: [opencv]}
episodes: 100
resources: {simulators: 2}
tracking: {wandb: auto}
scales:
  smoke: {episodes: 1, max_steps: 15, tasks: [pick_cube], policies: [ar_multitask]}
