#!/usr/bin/env bash
# Reproduces checkpoints/lerobot_dp_<task>_<n>: LeRobot Diffusion Policies trained by lerobot's own training loop
# (lerobot-train, in .venv-lerobot) on `pcd record` demonstrations exported as LeRobotDatasets, with the recipe of
# the authors' LeRobot port and the departures docs/policies.md ("LeRobot policies") and RESULTS.md name:
#   ResNet18 (not ImageNet-initialised: its weights cannot be downloaded here), n_obs_steps 2, horizon 32,
#   n_action_steps 16, 10,000 steps, batch 16, Adam at lr 1e-4 (lerobot's Diffusion preset otherwise);
#   departures asked for 2 cores: down_dims (64, 128, 256) and DDIM with 10 inference steps; 96 px frames, crop 84.
# Weights are committed as float16 (workers/policies/lerobot/half.py; 32 MB each).
# Resumable: demos on disk are kept, an exported dataset is reused, a finished checkpoint is not retrained.
# TASKS, DEMOS ("50 300"), EPISODES (recorded per task; failed expert episodes are dropped), STEPS, THREADS.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh
TASKS=(${TASKS:-put_on_plate bridge_carrot_plate})
RECIPE=(--policy.type=diffusion --policy.device=cpu --policy.push_to_hub=false
        --policy.pretrained_backbone_weights=null --policy.down_dims='[64,128,256]' --policy.crop_shape='[84,84]'
        --policy.n_obs_steps=2 --policy.horizon=32 --policy.n_action_steps=16
        --policy.noise_scheduler_type=DDIM --policy.num_inference_steps=10 --policy.optimizer_lr=1e-4
        --batch_size=16 --seed=0 --num_workers=0 --eval_freq=0 --wandb.enable=false)
STEPS=${STEPS:-10000}
for task in "${TASKS[@]}"; do
  pcd record --task "$task" --episodes "${EPISODES:-340}" --workers "${WORKERS:-1}"
  for n in ${DEMOS:-50 300}; do
    out="checkpoints/lerobot_dp_${task}_${n}"
    [ -f "$out/model.safetensors" ] && continue
    data=".cache/lerobot/${task}_${n}" run=".cache/lerobot/train_${task}_${n}"
    [ -f "$data/meta/info.json" ] || { rm -rf "$data"; pcd export-lerobot ".cache/demos/$task" "$data" --limit "$n"; }
    got=$(python -c "import json; print(json.load(open('$data/meta/info.json'))['total_episodes'])")
    [ "$got" = "$n" ] || { echo "only $got demonstrations of $task for $n: record more (EPISODES)" >&2; exit 1; }
    if [ -f "$run/checkpoints/last/pretrained_model/train_config.json" ]; then  # resume an interrupted run
      OMP_NUM_THREADS=${THREADS:-2} .venv-lerobot/bin/lerobot-train --resume=true \
        --config_path="$run/checkpoints/last/pretrained_model/train_config.json"
    else
      rm -rf "$run"
      OMP_NUM_THREADS=${THREADS:-2} HF_HUB_OFFLINE=1 .venv-lerobot/bin/lerobot-train "${RECIPE[@]}" \
        --dataset.repo_id="local/${task}_${n}" --dataset.root="$data" --steps="$STEPS" \
        --save_freq=1000 --output_dir="$run"
    fi
    python -m workers.policies.lerobot.half "$run/checkpoints/last/pretrained_model" "$out"
  done
done
