# Pre-registered (configs/preregistered/lerobot_authors.md): the authors' LeRobot setting on LeRobot Diffusion
# Policies trained by scripts/train_lerobot.sh. Seeds 0-99 in every cell, paired across arms and both stores.
# Sub-grids: 0, 1 the primary policies (50 demonstrations) on their task's training scenes and two shifts;
# 2 per-step re-planning on one cell; 3, 4 the secondary policies (300 demonstrations). Run in that order:
#   pcd sweep configs/preregistered/lerobot_authors.yaml configs/preregistered/lerobot_authors_base1.yaml --scale primary
#   ... --scale replanning, then --scale secondary (the Bridge task needs MS_ASSET_DIR: docs/bridge.md)
# This store: the mode-of-24 base, PCD as the authors run it (alpha 1, N 24, per chunk of 16), its placebo.
name: lerobot_authors
store: results/lerobot_authors.sqlite
tasks: [put_on_plate, bridge_carrot_plate]
policies: {dp_pop_50: checkpoints/lerobot_dp_put_on_plate_50, dp_bcp_50: checkpoints/lerobot_dp_bridge_carrot_plate_50,
           dp_pop_300: checkpoints/lerobot_dp_put_on_plate_300, dp_bcp_300: checkpoints/lerobot_dp_bridge_carrot_plate_300}
subgrids:
- tasks: [put_on_plate]
  policies: [dp_pop_50]
  shift: [train, distractors_many, dim]
  method: [base, pcd]
  alpha: [1.0]
  annotator: [gt, placebo]
  tracker: [gt]
  inpainter: [telea]
  decoder_preset: [reference]
  chunk_execution: [16]
- tasks: [bridge_carrot_plate]
  policies: [dp_bcp_50]
  shift: [train, bridge_distractors, bridge_dim]
  method: [base, pcd]
  alpha: [1.0]
  annotator: [gt, placebo]
  tracker: [gt]
  inpainter: [telea]
  decoder_preset: [reference]
  chunk_execution: [16]
- tasks: [put_on_plate]
  policies: [dp_pop_50]
  shift: [train]
  method: [base, pcd]
  alpha: [1.0]
  annotator: [gt, placebo]
  tracker: [gt]
  inpainter: [telea]
  decoder_preset: [reference]
  chunk_execution: [1]
- tasks: [put_on_plate]
  policies: [dp_pop_300]
  shift: [train, distractors_many, dim]
  method: [base, pcd]
  alpha: [1.0]
  annotator: [gt, placebo]
  tracker: [gt]
  inpainter: [telea]
  decoder_preset: [reference]
  chunk_execution: [16]
- tasks: [bridge_carrot_plate]
  policies: [dp_bcp_300]
  shift: [train, bridge_distractors, bridge_dim]
  method: [base, pcd]
  alpha: [1.0]
  annotator: [gt, placebo]
  tracker: [gt]
  inpainter: [telea]
  decoder_preset: [reference]
  chunk_execution: [16]
episodes: 100
resources: {simulators: 2}
tracking: {wandb: auto}
scales:
  primary:
    store: results/lerobot_authors.sqlite
    subgrids: [0, 1]
  replanning:
    store: results/lerobot_authors.sqlite
    subgrids: [2]
  secondary:
    store: results/lerobot_authors.sqlite
    subgrids: [3, 4]
  smoke:
    episodes: 1
    subgrids: [0]
    shifts: [train]
