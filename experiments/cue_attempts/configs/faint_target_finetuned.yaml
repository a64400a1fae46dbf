# #9, attempt 9 (RESULTS.md, section 2): scenes where the place target is hard to read and the cue easy
# (workers/simulators/scenes.py, "faint": the target close to the table's colour, the marker a large
# beacon, right in 80%); diffusion_multitask and flow_multitask500 fine-tuned on 392 such move_near demos
# (400 seeds, 8 expert failures) beside pick_cube and put_on_plate (experiments/cue_attempts/train_cue_attempts.sh,
# ATTEMPTS= FAINT=1). The check first:
#   pcd reliance experiments/cue_attempts/configs/faint_target_finetuned.yaml --seeds 100 --shift faint_cue_broken
# then base vs PCD (GT masks: the colour detector looks for the instruction's "green", which these
# scenes repaint, so annotation cells are not part of this attempt) on the faint scenes and with the
# beacon placed at random:
#   pcd sweep experiments/cue_attempts/configs/faint_target_finetuned.yaml
name: results_attempt9
study: main
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [move_near]
policies:
  diffusion_multitask_faint: experiments/cue_attempts/checkpoints/diffusion_multitask_faint
  flow_multitask500_faint: experiments/cue_attempts/checkpoints/flow_multitask500_faint
subgrids:
  - {method: [base], shift: [faint, faint_cue_broken]}
  - {method: [pcd], alpha: [1.0], annotator: [gt], tracker: [gt], shift: [faint, faint_cue_broken]}
episodes: 100
resources: {simulators: 2}
scales:
  diffusion: {policies: [diffusion_multitask_faint], store: experiments/cue_attempts/results.sqlite}
  flow: {policies: [flow_multitask500_faint], store: experiments/cue_attempts/results.sqlite}
  base: {subgrids: [0], store: experiments/cue_attempts/results.sqlite}  # the base on faint vs faint_cue_broken: does breaking the beacon cost episodes?
  flow_base: {policies: [flow_multitask500_faint], subgrids: [0], store: experiments/cue_attempts/results.sqlite}  # the cue follower alone
