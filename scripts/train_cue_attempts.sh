#!/usr/bin/env bash
# #9, attempts 3-5 at a policy that uses the object AND the cue (RESULTS.md, "Training scenes"):
# move_near scenes where the cue matters more (workers/simulators/scenes.py), 400 expert episodes each,
# the diffusion family, 4,000 steps.
#   attempt 3, shift decoy: a second green cube; only the marker (right in 80%) says which is the target
#   attempt 4, shift tint:  the table's colour encodes the target's xy (right in 80%)
#   attempt 5, shift wide_tint: the tint, and the target in any direction from the cube (no layout prior);
#     run as ATTEMPTS=wide_tint EPISODES=500 WORKERS=2
# `ATTEMPTS="tint"` runs one. Resumable: `pcd record` skips episodes on disk; a finished checkpoint is
# not retrained.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh
for shift in ${ATTEMPTS:-decoy tint}; do
  pcd record --task move_near --shift "$shift" --episodes "${EPISODES:-400}" --workers "${WORKERS:-1}"
  [ -f "checkpoints/diffusion_$shift/model.safetensors" ] ||
    pcd train --family diffusion --demos ".cache/demos/move_near_$shift" --out "checkpoints/diffusion_$shift" \
      --steps "${STEPS:-4000}" --seed 0 --threads "${THREADS:-1}"
done
