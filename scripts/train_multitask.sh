#!/usr/bin/env bash
# Reproduces the shipped multi-task checkpoints (checkpoints/{ar,diffusion,flow}_multitask):
# scripted-expert demos for three tasks, then one policy per family on all of them.
# Resumable: `pcd record` skips episodes already on disk; a finished checkpoint is not retrained.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh
pcd record --task pick_cube --episodes 300 --workers "${WORKERS:-1}"
pcd record --task move_near --episodes 150 --workers "${WORKERS:-1}"
pcd record --task put_on_plate --episodes 150 --workers "${WORKERS:-1}"
DEMOS=.cache/demos/pick_cube,.cache/demos/move_near,.cache/demos/put_on_plate
train() {  # family steps
  [ -f "checkpoints/$1_multitask/model.safetensors" ] && return 0
  pcd train --family "$1" --demos "$DEMOS" --out "checkpoints/$1_multitask" --steps "$2" --seed 0 --threads "${THREADS:-1}"
}
if [ "${PARALLEL:-0}" = 1 ]; then
  train flow 3000 & train ar 7000 & wait
  train diffusion 4000
else
  train flow 3000; train ar 7000; train diffusion 4000
fi
