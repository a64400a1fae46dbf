# How often the default preset's safeguards decide (`pcd_fallback`, share of PCD steps): one 100-episode
# PCD cell per family on pick_cube, ground-truth masks, Telea, alpha 1 (the default preset at the
# default alpha). `pcd sweep configs/checks/fallback.yaml` then `pcd status runs/fallback.sqlite`.
name: fallback_rates
store: runs/fallback.sqlite
tasks: [pick_cube]
policies:
  ar_pick_cube: checkpoints/ar_pick_cube
  diffusion_pick_cube: checkpoints/diffusion_pick_cube
  flow_multitask: checkpoints/flow_multitask
grid: {method: [pcd], alpha: [1.0], annotator: [gt], tracker: [gt], inpainter: [telea]}
episodes: 100
resources: {simulators: 2}
tracking: {wandb: "off"}
scales:
  smoke: {episodes: 1, policies: [diffusion_pick_cube]}
