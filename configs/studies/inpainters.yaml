# Study 4, inpainting: Telea and Navier-Stokes (OpenCV). LaMa joins with a user's TorchScript file:
# inpainter [..., lama] and masker_options: {lama: {lama_path: /models/big-lama.pt}}.
name: study_inpainters
study: inpainters
store: runs/studies.sqlite
tasks: [pick_cube]
policies:
  ar_multitask: checkpoints/ar_multitask
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask: checkpoints/flow_multitask
subgrids:
  - {method: [base]}
  - {method: [pcd], alpha: [1.0], inpainter: [telea, ns]}
episodes: 100
resources: {simulators: 2}
tracking: {wandb: auto}
scales:
  smoke: {episodes: 1, max_steps: 15, policies: [ar_multitask]}
