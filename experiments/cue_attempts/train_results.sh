#!/usr/bin/env bash
# #9, attempt 2 at policies that use the object (RESULTS.md, "Training scenes"): the same scenes
# (marker cue correct in 80% of episodes), >= 500 demonstrations per task, longer training.
# Resumable: `pcd record` skips episodes on disk; a finished checkpoint is not retrained.
set -euo pipefail
cd "$(dirname "$0")/../.."
source scripts/env.sh
for task in move_near put_on_plate pick_cube; do
  pcd record --task "$task" --episodes 500 --workers "${WORKERS:-1}"
done
DEMOS=.cache/demos/pick_cube,.cache/demos/move_near,.cache/demos/put_on_plate
train() {  # family steps
  [ -f "experiments/cue_attempts/checkpoints/$1_multitask500/model.safetensors" ] && return 0
  pcd train --family "$1" --demos "$DEMOS" --out "experiments/cue_attempts/checkpoints/$1_multitask500" --steps "$2" --seed 0 \
    --threads "${THREADS:-1}"
}
for job in ${FAMILIES:-flow:6000}; do  # add ar:8000 diffusion:4000 for the other families
  train "${job%%:*}" "${job##*:}"
done
