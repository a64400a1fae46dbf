# #9, attempt 5 (RESULTS.md, section 2): the diffusion policy trained on 500 move_near scenes with the
# wide layout (the target in any direction from the cube) and the table tint cue, right in 80%
# (scripts/train_cue_attempts.sh, ATTEMPTS=wide_tint EPISODES=500 WORKERS=2). The check first:
#   pcd reliance configs/results/attempt5.yaml --seeds 100 --shift wide_tint_cue_broken
# then base vs PCD (GT masks; the table is never masked, so p_masked still sees the tint) on its
# training scenes and with the cue broken:
#   pcd sweep configs/results/attempt5.yaml
name: results_attempt5
study: main
store: results/results.sqlite
tasks: [move_near]
policies:
  diffusion_wide_tint: checkpoints/diffusion_wide_tint
subgrids:
  - {method: [base], shift: [wide_tint, wide_tint_cue_broken]}
  - {method: [pcd], alpha: [0.2, 1.0], annotator: [gt], tracker: [gt], shift: [wide_tint, wide_tint_cue_broken]}
episodes: 100
resources: {simulators: 2}
scales:
  base: {subgrids: [0], shifts: [wide_tint], store: results/results.sqlite}  # does it solve its own scenes?
