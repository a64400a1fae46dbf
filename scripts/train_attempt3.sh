#!/usr/bin/env bash
# #9, attempt 3 at a policy that uses the object AND the cue (RESULTS.md, "Training scenes"): move_near
# with a decoy (a second green cube; only the marker, right in 80% of episodes, says which one is the
# target; workers/simulators/scenes.py). 400 expert episodes, the diffusion family, 4,000 steps.
# Resumable: `pcd record` skips episodes on disk; a finished checkpoint is not retrained.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh
pcd record --task move_near --shift decoy --episodes "${EPISODES:-400}" --workers "${WORKERS:-1}"
[ -f checkpoints/diffusion_decoy/model.safetensors ] ||
  pcd train --family diffusion --demos .cache/demos/move_near_decoy --out checkpoints/diffusion_decoy \
    --steps "${STEPS:-4000}" --seed 0 --threads "${THREADS:-1}"
