# Study 10, computational overhead: per-decision latency and the replica's memory, base vs PCD, per
# family (the controlled, side-by-side measurement is benchmarks/policy_replica.py).
name: study_overhead
study: overhead
store: runs/studies.sqlite
tasks: [pick_cube]
policies:
  ar_multitask: checkpoints/ar_multitask
  diffusion_multitask: checkpoints/diffusion_multitask
  flow_multitask: checkpoints/flow_multitask
grid: {method: [base, pcd], alpha: [1.0]}
episodes: 20
resources: {simulators: 1, policy_placement: replica}  # the replica reports its resident memory
tracking: {wandb: auto}
scales:
  smoke: {episodes: 1, max_steps: 15}
