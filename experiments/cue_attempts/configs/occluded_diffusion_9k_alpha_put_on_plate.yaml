# #9, the alpha ablation of attempt 13's diffusion policy on a second task (RESULTS.md, section 5):
# put_on_plate on its training scenes and with the marker cue broken, base vs PCD with GT masks at
# alpha 0.2 and 0.5 (alpha 1 and the base are occluded_diffusion_9k_put_on_plate.yaml's trials: same ids, run once),
# 100 paired episodes per cell. On move_near's beacon scenes alpha 0.2 tied or passed the base
# (occluded_diffusion_9k_alpha.yaml); this asks whether it does where the policy reads the objects and not the cue.
#   pcd sweep experiments/cue_attempts/configs/occluded_diffusion_9k_alpha_put_on_plate.yaml
name: results_attempt13_alpha_put_on_plate
study: alpha
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [put_on_plate]
policies:
  diffusion_multitask_occluded9k: checkpoints/diffusion_multitask_occluded9k  # attempt 13
subgrids:
  - {method: [base], shift: [train, cue_broken]}
  - {method: [pcd], alpha: [0.2, 0.5, 1.0], annotator: [gt], tracker: [gt], shift: [train, cue_broken]}
episodes: 100
resources: {simulators: 2}
