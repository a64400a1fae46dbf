# #9, attempt 8 (RESULTS.md, section 2): the policies that already read the objects (diffusion_multitask;
# flow_multitask500, attempt 2; ar_multitask, which reads them on put_on_plate only) fine-tuned on attempt 3's decoy move_near scenes beside pick_cube and
# put_on_plate (experiments/cue_attempts/train_cue_attempts.sh, ATTEMPTS=decoy FINETUNE=1): on a decoy scene the objects
# leave two candidate targets and only the marker (right in 80%) says which. The check first:
#   pcd reliance experiments/cue_attempts/configs/decoy_finetuned_families.yaml --seeds 100 --shift decoy_cue_broken
# then base vs PCD (GT masks; the decoy is not a task object, so it is never masked) on the decoy scenes
# and with the marker placed at random:
#   pcd sweep experiments/cue_attempts/configs/decoy_finetuned_families.yaml --scale tuned
# and, for reference, the policies they started from on the same scenes (base only):
#   pcd sweep experiments/cue_attempts/configs/decoy_finetuned_families.yaml --scale reference
name: results_attempt8
study: main
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [move_near]
policies:
  diffusion_multitask_decoy: experiments/cue_attempts/checkpoints/diffusion_multitask_decoy
  flow_multitask500_decoy: experiments/cue_attempts/checkpoints/flow_multitask500_decoy
  ar_multitask_decoy: experiments/cue_attempts/checkpoints/ar_multitask_decoy
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask500: experiments/cue_attempts/checkpoints/flow_multitask500
  ar_multitask: checkpoints/ar_multitask
subgrids:
  - {method: [base], shift: [decoy, decoy_cue_broken]}
  - {method: [pcd], alpha: [1.0], annotator: [gt], tracker: [gt], shift: [decoy, decoy_cue_broken]}
episodes: 100
resources: {simulators: 2}
scales:
  tuned: {policies: [diffusion_multitask_decoy, flow_multitask500_decoy, ar_multitask_decoy], store: experiments/cue_attempts/results.sqlite}
  reference: {policies: [diffusion_multitask, flow_multitask500, ar_multitask], subgrids: [0], store: experiments/cue_attempts/results.sqlite}
  diffusion: {policies: [diffusion_multitask_decoy], store: experiments/cue_attempts/results.sqlite}
  flow: {policies: [flow_multitask500_decoy], store: experiments/cue_attempts/results.sqlite}
  token: {policies: [ar_multitask_decoy], store: experiments/cue_attempts/results.sqlite}
