# #9, the alpha ablation (RESULTS.md): one task per family, training scenes, 100 paired episodes per
# cell, GT masks. Base and alpha = 1 are the same trials as main.yaml's (same ids, run once).
#   pcd sweep experiments/cue_attempts/configs/multitask_alpha.yaml --scale diffusion
#   pcd sweep experiments/cue_attempts/configs/multitask_alpha.yaml --scale token      # ar_multitask on put_on_plate (the task the check passes it on)
#   pcd sweep experiments/cue_attempts/configs/multitask_alpha.yaml --scale token_cue_broken  # the same on cue-broken scenes
#   pcd sweep experiments/cue_attempts/configs/multitask_alpha.yaml --scale flow       # flow_multitask500 (attempt 2) on move_near, where it uses the object
#   pcd sweep experiments/cue_attempts/configs/multitask_alpha.yaml                    # every family
name: results_alpha
study: alpha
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
  - {method: [pcd], alpha: [0.2, 0.5, 1.0], annotator: [gt], tracker: [gt], shift: [train, cue_broken]}
episodes: 100
resources: {simulators: 2}
scales:
  diffusion: {policies: [diffusion_multitask], tasks: [move_near], shifts: [train], store: experiments/cue_attempts/results.sqlite}
  token: {policies: [ar_multitask], tasks: [put_on_plate], shifts: [train], store: experiments/cue_attempts/results.sqlite}
  token_cue_broken: {policies: [ar_multitask], tasks: [put_on_plate], shifts: [cue_broken], store: experiments/cue_attempts/results.sqlite}
  flow: {policies: [flow_multitask500], tasks: [move_near], shifts: [train], store: experiments/cue_attempts/results.sqlite}
