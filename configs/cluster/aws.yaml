# AWS cluster for `ray up` / `ray submit`: CPU nodes for simulators, GPU nodes for policy replicas
# and SAM2 maskers. Set ImageId to an Ubuntu/Debian AMI in your region (with NVIDIA drivers for the
# GPU type) and the region. Custom resources place the actors:
#   simulator: ManiSkill worker slots   policy: policy replicas   masker: masker services.
cluster_name: pcd-aws
max_workers: 20
upscaling_speed: 1.0
idle_timeout_minutes: 10
provider:
  type: aws
  region: us-west-2
  cache_stopped_nodes: false
auth:
  ssh_user: ubuntu
available_node_types:
  head:
    node_config:
      InstanceType: m6i.2xlarge
      ImageId: ami-0123456789abcdef0   # replace
    resources: {"CPU": 8}
    min_workers: 0
    max_workers: 0
  sim_cpu:
    node_config:
      InstanceType: c6i.8xlarge
      ImageId: ami-0123456789abcdef0   # replace
    resources: {"CPU": 32, "simulator": 30}
    min_workers: 0
    max_workers: 16
  policy_gpu:
    node_config:
      InstanceType: g5.2xlarge
      ImageId: ami-0123456789abcdef0   # replace (needs NVIDIA drivers)
    resources: {"CPU": 8, "GPU": 1, "policy": 4, "masker": 2}
    min_workers: 0
    max_workers: 4
head_node_type: head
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
    --autoscaling-config=~/ray_bootstrap_config.yaml
worker_start_ray_commands:
  - ray stop
  - cd ~/pcd && source scripts/env.sh && ray start --address=$RAY_HEAD_IP:6379
