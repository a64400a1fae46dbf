# Study 1, the main table: tasks x policy families x {base, PCD-point, PCD-box, PCD-detector, PCD-gt, placebo}.
# Point and box annotation are tracked with OpenCV (no SAM2 weights here); the detector is the colour
# detector (Grounding DINO needs a user's weights: add it with masker_options.grounding_dino).
# Full: pcd sweep configs/studies/main.yaml     Smoke (tests): pcd sweep configs/studies/main.yaml --scale smoke
name: study_main
study: main
store: runs/studies.sqlite
tasks: [pick_cube, move_near, put_on_plate]
policies:
  ar_multitask: checkpoints/ar_multitask
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask: checkpoints/flow_multitask
subgrids:
  - {method: [base]}
  - {method: [pcd], alpha: [1.0], annotator: [point, box, color_detector], tracker: [opencv], inpainter: [telea]}
  # The placebo arm: the ground-truth mask moved off the task objects (same area and shape), inpainted the
  # same way, beside PCD with that ground-truth mask. If PCD's effect comes from the object, placebo = base.
  - {method: [pcd], alpha: [1.0], annotator: [gt, placebo], tracker: [gt], inpainter: [telea]}
episodes: 100
resources: {simulators: 2}
tracking: {wandb: auto}
scales:
  smoke: {episodes: 1, max_steps: 15, tasks: [pick_cube], policies: [ar_multitask]}
