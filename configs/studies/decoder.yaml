# Study 11, the decoder's knobs: each knob varied alone from the default preset (alpha 1, GT masks,
# Telea), beside the base, the authors' reference preset and the placebo mask. Token policies vary the
# plausibility cutoff; sample policies the keep threshold and the bandwidth factor; every family the
# contrasted dims, the step window and the gripper phase.
name: study_decoder
study: decoder
store: runs/studies.sqlite
tasks: [pick_cube]
policies:
  ar_multitask: checkpoints/ar_multitask
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask: checkpoints/flow_multitask
subgrids:
  - {method: [base]}
  - {method: [pcd], decoder_preset: [default, reference], annotator: [gt, placebo]}
  - {method: [pcd], plausibility: [0.1]}
  - {method: [pcd], keep_threshold: [0.3, 0.7]}
  - {method: [pcd], bandwidth_factor: [1.0, 3.0]}
  - {method: [pcd], contrast_dims: [translation, xy]}
  - {method: [pcd], pcd_steps: [[0, 30]]}
  - {method: [pcd], gripper_phase: [open, closed]}
episodes: 100
resources: {simulators: 2}
tracking: {wandb: auto}
scales:
  smoke: {episodes: 1, max_steps: 15, policies: [diffusion_multitask]}  # token plausibility: tests/test_pcd_tokens.py
