# Study 12, the positive control: the synthetic control policy (workers/policies/control.py), whose
# action distribution mixes an object-implied and a cue-implied belief with the cue's weight pi_c, on
# cue-broken scenes (the marker placed at random), base against PCD. The prediction it is run against was
# committed first: docs/positive_control_prediction.md (scripts/control_prediction.py). Arms per policy:
# base; PCD at alpha 0.2 and 1 (GT masks, Telea, every task object masked: strategy all); alpha 1 with only
# the place target masked (strategy second); alpha 1 with the token plausibility cutoff 0.1 (token policies;
# a sample policy's cell is its alpha 1 cell); alpha 1 with the placebo mask. Token policies: 6 cells,
# sample policies (KDE-PM, keep 0.5): 5, per task; 33 cells x 2 tasks x 100 paired seeds = 6,600 episodes.
name: study_positive_control
study: positive_control
store: results/positive_control.sqlite
tasks: [move_near, put_on_plate]
policies:
  control_token_pc000: checkpoints/control_token_pc000
  control_token_pc060: checkpoints/control_token_pc060
  control_token_pc075: checkpoints/control_token_pc075
  control_sample_pc000: checkpoints/control_sample_pc000
  control_sample_pc060: checkpoints/control_sample_pc060
  control_sample_pc075: checkpoints/control_sample_pc075
subgrids:
  - {method: [base], shift: [cue_broken]}
  - {method: [pcd], alpha: [0.2, 1.0], shift: [cue_broken]}
  - {method: [pcd], strategy: [second], shift: [cue_broken]}
  - {method: [pcd], plausibility: [0.1], shift: [cue_broken]}
  - {method: [pcd], annotator: [placebo], shift: [cue_broken]}
episodes: 100
seed_base: 20000  # fresh seeds: no study has run these
resources: {simulators: 2}
tracking: {wandb: auto}
scales:
  smoke: {episodes: 1, max_steps: 15, tasks: [move_near], policies: [control_token_pc060, control_sample_pc075]}
