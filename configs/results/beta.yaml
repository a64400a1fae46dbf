# #9, the beta ablation (RESULTS.md): beta-masking (a share beta of each mask left unmasked) at the
# alpha the alpha ablation picks, one task per family, 100 paired episodes per cell.
#   pcd sweep configs/results/beta.yaml --scale diffusion
name: results_beta
study: beta
store: results/results.sqlite
tasks: [move_near, put_on_plate]
policies:
  ar_multitask: checkpoints/ar_multitask
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask: checkpoints/flow_multitask
subgrids:
  - {method: [base], shift: [train, cue_broken]}
  - {method: [pcd], alpha: [0.2], beta: [0.0, 0.2, 0.4, 0.6], annotator: [gt], tracker: [gt], shift: [train, cue_broken]}
episodes: 100
resources: {simulators: 2}
scales:
  diffusion: {policies: [diffusion_multitask], tasks: [move_near], shifts: [train], store: results/results.sqlite}
  token: {policies: [ar_multitask], tasks: [put_on_plate], store: results/results.sqlite}
