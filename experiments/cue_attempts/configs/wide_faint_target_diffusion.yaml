# #9, attempt 10 (RESULTS.md, section 2): attempt 9's faint target and beacon in the wide layout (the
# target in any direction from the cube, so no layout prior tells the policy where to carry it);
# diffusion_multitask fine-tuned on 374 such move_near demos (400 seeds, 26 expert failures) beside
# pick_cube and put_on_plate (experiments/cue_attempts/train_cue_attempts.sh, ATTEMPTS= WIDE_FAINT=1). The check first:
#   pcd reliance experiments/cue_attempts/configs/wide_faint_target_diffusion.yaml --seeds 100 --shift wide_faint_cue_broken
# then base vs PCD (GT masks, as in attempt 9) on its training scenes and with the beacon placed at random:
#   pcd sweep experiments/cue_attempts/configs/wide_faint_target_diffusion.yaml
name: results_attempt10
study: main
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [move_near]
policies:
  diffusion_multitask_wide_faint: checkpoints/diffusion_multitask_wide_faint
subgrids:
  - {method: [base], shift: [wide_faint, wide_faint_cue_broken]}
  - {method: [pcd], alpha: [1.0], annotator: [gt], tracker: [gt], shift: [wide_faint, wide_faint_cue_broken]}
episodes: 100
resources: {simulators: 2}
scales:
  base: {subgrids: [0], store: experiments/cue_attempts/results.sqlite}
