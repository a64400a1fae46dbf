# The paper's own benchmark: SIMPLER's Bridge scenes (WidowX, SIMPLER's 3rd_view_camera at 640x480 with
# the real photo behind the table), with the project's Bridge policies (scripts/train_bridge.sh). Every arm
# runs on the same seeds:
#   - each family's base success on the training scenes and on each Bridge scene shift (docs/bridge.md);
#   - PCD with ground-truth masks at alpha 0.2 (the paper's pi0 setting) and 1, and the placebo mask (the GT
#     mask moved off the task objects, same area and shape) at alpha 1, on the training scenes.
# SIMPLER's scenes place the objects on a fixed grid of 24 episodes per task; seed k is episode k mod 24, so
# 100 seeds visit each placement 4-5 times, and two seeds on one placement differ only in the policy's own
# sampling (a greedy token policy repeats itself: scripts/bridge_table.py tests over placements too).
# The endpoint is any-step success (the env's evaluate()); final-step success is reported beside it.
# Needs the Bridge assets (MS_ASSET_DIR, docs/bridge.md).
#   pcd sweep configs/studies/bridge.yaml [--scale training_scenes]   Smoke (tests): --scale smoke
#   python scripts/bridge_table.py   the tables (RESULTS.md)
name: study_bridge
study: bridge
store: results/bridge.sqlite
tasks: [bridge_carrot_plate, bridge_spoon_towel, bridge_stack_cube]
policies:
  ar_bridge: checkpoints/ar_bridge
  diffusion_bridge: checkpoints/diffusion_bridge
  flow_bridge: checkpoints/flow_bridge
subgrids:
  - {method: [base], shift: [train, bridge_dim, bridge_bright, bridge_distractors, bridge_other_photo, bridge_off_grid]}
  - {method: [pcd], alpha: [0.2, 1.0], annotator: [gt], tracker: [gt], inpainter: [telea]}
  - {method: [pcd], alpha: [1.0], annotator: [placebo], tracker: [gt], inpainter: [telea]}
episodes: 100
resources: {simulators: 2}
tracking: {wandb: auto}
scales:
  smoke: {episodes: 1, max_steps: 15, tasks: [bridge_carrot_plate], policies: [diffusion_bridge], shifts: [train, bridge_dim]}
  # the PCD comparison first (the base, PCD and the placebo on the training scenes), into the study's store;
  # the full run then adds the shifted scenes' base
  training_scenes: {shifts: [train], store: results/bridge.sqlite}
  # the same trials for two of the families (the flow policy's are run once it is retrained: docs/bridge.md)
  training_scenes_ar_diffusion: {shifts: [train], policies: [ar_bridge, diffusion_bridge], store: results/bridge.sqlite}
  # then their shifted scenes' base (every arm above for these two families)
  ar_diffusion: {policies: [ar_bridge, diffusion_bridge], store: results/bridge.sqlite}
  # the shifted scenes' base again, every family, after the background-photo fix (docs/bridge.md): in
  # results/bridge.sqlite about 20% of these trials saw the wrong photo (scripts/bridge_overlay_audit.py)
  shifted_base:
    subgrids: [0]
    shifts: [bridge_dim, bridge_bright, bridge_distractors, bridge_other_photo, bridge_off_grid]
    store: results/bridge_shifted_base.sqlite
