# #9, the beta ablation (RESULTS.md): beta-masking (a share beta of each mask left unmasked) at the
# alpha the alpha ablation picks, one task per family, 100 paired episodes per cell.
#   pcd sweep experiments/cue_attempts/configs/multitask_beta.yaml --scale diffusion
#   pcd sweep experiments/cue_attempts/configs/multitask_beta.yaml --scale token      # ar_multitask on put_on_plate (the task the check passes it on)
#   pcd sweep experiments/cue_attempts/configs/multitask_beta.yaml --scale token_cue_broken  # the same on cue-broken scenes
#   pcd sweep experiments/cue_attempts/configs/multitask_beta.yaml --scale flow       # flow_multitask500 (attempt 2) on move_near, where it uses the object
name: results_beta
study: beta
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [move_near, put_on_plate]
policies:
  ar_multitask: checkpoints/ar_multitask
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask: checkpoints/flow_multitask
  flow_multitask500: experiments/cue_attempts/checkpoints/flow_multitask500
subgrids:
  - {method: [base], shift: [train, cue_broken]}
  - {method: [pcd], alpha: [0.2], beta: [0.0, 0.2, 0.4, 0.6], annotator: [gt], tracker: [gt], shift: [train, cue_broken]}
episodes: 100
resources: {simulators: 2}
scales:
  diffusion: {policies: [diffusion_multitask], tasks: [move_near], shifts: [train], store: experiments/cue_attempts/results.sqlite}
  token: {policies: [ar_multitask], tasks: [put_on_plate], shifts: [train], store: experiments/cue_attempts/results.sqlite}
  token_cue_broken: {policies: [ar_multitask], tasks: [put_on_plate], shifts: [cue_broken], store: experiments/cue_attempts/results.sqlite}
  flow: {policies: [flow_multitask500], tasks: [move_near], shifts: [train], store: experiments/cue_attempts/results.sqlite}
