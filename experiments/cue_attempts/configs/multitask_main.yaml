# #9, the main comparison on the shipped multi-task policies (RESULTS.md): the two tabletop tasks they
# were trained on x {base, PCD with GT masks, PCD with point / box / colour-detector annotation} x
# training scenes and the cue-broken shift, 100 paired episodes per cell. Resumable: rerun the same
# command after any interruption; finished trials are never rerun.
#   pcd reliance experiments/cue_attempts/configs/multitask_main.yaml --seeds 100      # the pre-study check first
#   pcd sweep experiments/cue_attempts/configs/multitask_main.yaml --scale diffusion_gt  # base + GT masks, the family the check passes
#   pcd sweep experiments/cue_attempts/configs/multitask_main.yaml --scale diffusion_annotation  # + point, box, detector on move_near
#   pcd sweep experiments/cue_attempts/configs/multitask_main.yaml --scale diffusion     # + point, box, detector annotation
#   pcd sweep experiments/cue_attempts/configs/multitask_main.yaml --scale families_move_near  # token + flow, base + GT masks
#   pcd sweep experiments/cue_attempts/configs/multitask_main.yaml --scale token_put_on_plate  # the token policy where it uses object and cue
#   pcd sweep experiments/cue_attempts/configs/multitask_main.yaml --scale token_put_on_plate_annotation  # + point, box, detector there
#   pcd sweep experiments/cue_attempts/configs/multitask_main.yaml --scale families_gt   # token + flow, base + GT masks, every cell
#   pcd sweep experiments/cue_attempts/configs/multitask_main.yaml --scale token_move_near_annotation    # point, box, detector: token, move_near
#   pcd sweep experiments/cue_attempts/configs/multitask_main.yaml --scale flow_move_near_annotation     # the same for the flow policy
#   pcd sweep experiments/cue_attempts/configs/multitask_main.yaml --scale flow_put_on_plate_annotation  # and on put_on_plate
#   pcd sweep experiments/cue_attempts/configs/multitask_main.yaml                     # all three families
name: results_main
study: main
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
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
  diffusion_gt: {policies: [diffusion_multitask], subgrids: [0, 1], store: experiments/cue_attempts/results.sqlite}
  diffusion: {policies: [diffusion_multitask], store: experiments/cue_attempts/results.sqlite}
  diffusion_annotation: {policies: [diffusion_multitask], tasks: [move_near], subgrids: [0, 2], store: experiments/cue_attempts/results.sqlite}
  families_move_near: {policies: [ar_multitask, flow_multitask], tasks: [move_near], subgrids: [0, 1], shifts: [train],
                       store: experiments/cue_attempts/results.sqlite}
  token_put_on_plate: {policies: [ar_multitask], tasks: [put_on_plate], subgrids: [0, 1], store: experiments/cue_attempts/results.sqlite}
  token_put_on_plate_annotation: {policies: [ar_multitask], tasks: [put_on_plate], subgrids: [0, 2],
                                  store: experiments/cue_attempts/results.sqlite}
  families_gt: {policies: [ar_multitask, flow_multitask], subgrids: [0, 1], store: experiments/cue_attempts/results.sqlite}
  token_move_near_annotation: {policies: [ar_multitask], tasks: [move_near], subgrids: [0, 2],
                               store: experiments/cue_attempts/results.sqlite}
  flow_move_near_annotation: {policies: [flow_multitask], tasks: [move_near], subgrids: [0, 2],
                              store: experiments/cue_attempts/results.sqlite}
  flow_put_on_plate_annotation: {policies: [flow_multitask], tasks: [put_on_plate], subgrids: [0, 2],
                                 store: experiments/cue_attempts/results.sqlite}
