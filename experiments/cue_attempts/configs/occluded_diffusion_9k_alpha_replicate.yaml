# #9, attempt 13's alpha ablation (occluded_diffusion_9k_alpha.yaml), its one cell above the base replicated: alpha = 0.2
# with GT masks on the beacon-random scenes came out 92% against the base's 84% on seeds 0-99 (p = 0.057);
# here the base and that cell on seeds 0-199 (the first 100 are occluded_diffusion_9k_alpha.yaml's trials, same ids,
# run once; 200 new episodes):
#   pcd sweep experiments/cue_attempts/configs/occluded_diffusion_9k_alpha_replicate.yaml
name: results_attempt13_alpha_replicate
study: alpha
store: experiments/cue_attempts/results.sqlite
shift_files: [experiments/cue_attempts/shifts.yaml]  # the record\'s scenes
tasks: [move_near]
policies:
  diffusion_multitask_occluded9k: checkpoints/diffusion_multitask_occluded9k
subgrids:
  - {method: [base], shift: [beacon_cue_broken]}
  - {method: [pcd], alpha: [0.2], annotator: [gt], tracker: [gt], shift: [beacon_cue_broken]}
episodes: 200
resources: {simulators: 2}
