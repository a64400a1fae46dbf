#!/usr/bin/env bash
# Reproduces checkpoints/ar_wrist_single and ar_wrist_multi (#8): scripted-expert demos of
# move_near_wrist (base + hand camera), then one token policy per view set. Resumable.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh
pcd record --task move_near_wrist --episodes "${EPISODES:-100}" --workers "${WORKERS:-1}"
train() {  # name cameras steps
  [ -f "checkpoints/$1/model.safetensors" ] && return 0
  pcd train --family ar --demos .cache/demos/move_near_wrist --cameras "$2" --out "checkpoints/$1" \
    --steps "$3" --seed 0 --threads "${THREADS:-1}"
}
train ar_wrist_single base_camera 2500 &
train ar_wrist_multi base_camera,hand_camera 1500 &  # two images per step: fewer steps in the time
wait
