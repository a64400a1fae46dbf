# On-prem cluster for `ray up` / `ray submit` (Ray's local node provider: machines you already have).
# Replace the host names; every node needs SSH access from where you run `ray up`.
# Custom resources tell the scheduler where each actor may go:
#   simulator: ManiSkill worker slots (1 CPU, ~1 GB each)   policy / masker: replica slots (GPU nodes).
cluster_name: pcd-onprem
provider:
  type: local
  head_ip: pcd-head.example.internal
  worker_ips: [pcd-sim-1.example.internal, pcd-sim-2.example.internal, pcd-gpu-1.example.internal]
auth:
  ssh_user: pcd
  ssh_private_key: ~/.ssh/id_ed25519
min_workers: 3
max_workers: 3
upscaling_speed: 1.0
idle_timeout_minutes: 30
file_mounts:
  ~/pcd: .
rsync_exclude: [".venv", ".cache", "runs", "**/__pycache__"]
setup_commands:
  - cd ~/pcd && bash scripts/setup.sh
  - grep -q pcd/scripts/env.sh ~/.bashrc || echo "source ~/pcd/scripts/env.sh" >> ~/.bashrc
head_start_ray_commands:
  - ray stop
  - >-
    cd ~/pcd && source scripts/env.sh && ray start --head --port=6379 --dashboard-host=127.0.0.1
    --autoscaling-config=~/ray_bootstrap_config.yaml --resources='{"masker": 1, "policy": 1}'
worker_start_ray_commands:
  - ray stop
  - >-
    cd ~/pcd && source scripts/env.sh && ray start --address=$RAY_HEAD_IP:6379
    --resources='{"simulator": 14}'
