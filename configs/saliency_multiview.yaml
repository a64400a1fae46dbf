# The saliency check: base vs PCD episodes of the two-view wrist policy with frames saved, then
#   pcd saliency runs/saliency_multiview.sqlite && pcd report runs/saliency_multiview.sqlite
# ("saliency in objects": the share of gradient saliency inside the ground-truth task objects).
name: saliency_multiview
study: multiview
store: runs/saliency_multiview.sqlite
tasks: [move_near_wrist]
policies:
  ar_wrist_multi: checkpoints/ar_wrist_multi
grid: {method: [base, pcd], alpha: [1.0]}
episodes: 3
save_frames: true
resources: {simulators: 1}
tracking: {wandb: "off"}
