# #9, visual shifts (RESULTS.md): the paper's setting is a visual gap (new backgrounds, clutter), not
# a broken cue. The diffusion policy (the one the pre-study check passes on every task) under a
# textured table and five distractor objects, base vs PCD with GT masks at alpha 0.2 and 1, 100 paired
# episodes per cell. Resumable: rerun the same command after any interruption.
#   pcd sweep experiments/cue_attempts/configs/multitask_visual_shifts.yaml --scale diffusion
#   pcd sweep experiments/cue_attempts/configs/multitask_visual_shifts.yaml                     # all three families
name: results_visual_shifts
study: shifts
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [move_near]
policies:
  ar_multitask: checkpoints/ar_multitask
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask: checkpoints/flow_multitask
subgrids:
  - {method: [base], shift: [table_texture, distractors_many]}
  - {method: [pcd], alpha: [0.2, 1.0], annotator: [gt], tracker: [gt], shift: [table_texture, distractors_many]}
episodes: 100
resources: {simulators: 2}
scales:
  diffusion: {policies: [diffusion_multitask], store: experiments/cue_attempts/results.sqlite}
