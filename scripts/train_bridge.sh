#!/usr/bin/env bash
# Reproduces checkpoints/{ar,diffusion,flow}_bridge (#29): scripted-expert demos of the three runnable SIMPLER
# Bridge tasks (SIMPLER's 3rd_view_camera at 640x480 with the real photo, stored at the policies' 128 px), then
# one policy per family on all three. Needs the Bridge assets: MS_ASSET_DIR (see docs/bridge.md).
# Resumable: `pcd record` skips episodes already on disk; a finished checkpoint is not retrained.
# EPISODES: episodes recorded per task (an episode the expert fails is dropped, so keep it above 300).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh
pcd assets check --task bridge_carrot_plate --task bridge_spoon_towel --task bridge_stack_cube
TASKS=(bridge_carrot_plate bridge_spoon_towel bridge_stack_cube)
for task in "${TASKS[@]}"; do
  pcd record --task "$task" --episodes "${EPISODES:-330}" --workers "${WORKERS:-1}"
done
DEMOS=$(printf '.cache/demos/%s,' "${TASKS[@]}"); DEMOS=${DEMOS%,}
train() {  # family steps [more pcd train options]
  [ -f "checkpoints/$1_bridge/model.safetensors" ] && return 0
  pcd train --family "$1" --demos "$DEMOS" --cameras 3rd_view_camera --out "checkpoints/$1_bridge" \
    --steps "$2" --seed 0 --threads "${THREADS:-1}" "${@:3}"
}
# The diffusion and flow policies see through the token policy's image encoder, frozen (--vision-from): trained
# from scratch on these scenes they ignored the image (docs/bridge.md), so they train after ar. The diffusion
# policy copies the CNN; the flow policy's SigLIP tower first learns to give the CNN's keypoints (distilled).
diffusion() { train diffusion 12000 --vision-from checkpoints/ar_bridge --threads 2; }  # as shipped: 2 threads, 14 min
flow() { train flow 9000 --vision-from checkpoints/ar_bridge --distill-steps 2000 --threads 2; }  # as shipped: 29 min
if [ "${PARALLEL:-0}" = 1 ]; then  # 2 cores: the token policy, then the other two side by side
  train ar 7000
  diffusion & d=$!
  flow & f=$!
  rc=0; wait "$d" || rc=$?; wait "$f" || rc=$?  # both finish; either failing fails the script
  exit "$rc"
else
  train ar 7000; diffusion; flow
fi
