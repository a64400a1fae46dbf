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
cd "$(dirname "$0")/../.."
# Where a checkpoint lives: the product's checkpoints/ for the policies the product ships or tests
# (the pre-registered test's three), this folder's checkpoints/ for the rest of the campaign.
ckpt() {
  case $1 in
    ar_multitask | diffusion_multitask | flow_multitask | diffusion_multitask_occluded9k | \
      diffusion_multitask_mostly_occluded | diffusion_multitask_wide_faint) echo "checkpoints/$1" ;;
    *) echo "experiments/cue_attempts/checkpoints/$1" ;;
  esac
}
source scripts/env.sh
for shift in ${ATTEMPTS-decoy tint}; do
  pcd record --task move_near --shift "$shift" --episodes "${EPISODES:-400}" --workers "${WORKERS:-1}"
  [ -f "$(ckpt "diffusion_$shift")/model.safetensors" ] ||
    pcd train --family diffusion --demos ".cache/demos/move_near_$shift" --out "$(ckpt "diffusion_$shift")" \
      --steps "${STEPS:-4000}" --seed 0 --threads "${THREADS:-1}"
done
# attempt 6: the wide tint scenes in two-task training (pick_cube's ~500 demos beside them): the
# multi-task diffusion policy of #4 is the one that learned to read the objects. Run as ATTEMPTS=
# (none of the above) MULTITASK=1 after attempt 5's recording.
if [ "${MULTITASK:-0}" = 1 ]; then
  pcd record --task pick_cube --episodes 500 --workers "${WORKERS:-1}"
  [ -f experiments/cue_attempts/checkpoints/diffusion_wide_tint_mt/model.safetensors ] ||
    pcd train --family diffusion --demos .cache/demos/pick_cube,.cache/demos/move_near_wide_tint \
      --out experiments/cue_attempts/checkpoints/diffusion_wide_tint_mt --steps "${STEPS:-4000}" --seed 0 --threads "${THREADS:-1}"
fi
# attempt 7: attempt 6's data, three times the training (12,000 steps; the flow policy of attempt 2
# began to read the objects with more data and steps). Run as ATTEMPTS= LONG=1.
if [ "${LONG:-0}" = 1 ]; then
  [ -f experiments/cue_attempts/checkpoints/diffusion_wide_tint_mt12k/model.safetensors ] ||
    pcd train --family diffusion --demos .cache/demos/pick_cube,.cache/demos/move_near_wide_tint \
      --out experiments/cue_attempts/checkpoints/diffusion_wide_tint_mt12k --steps 12000 --seed 0 --threads "${THREADS:-1}"
fi
# Attempts 8-10: fine-tune "family:checkpoint" pairs (FROM overrides them) on the move_near_<shift> demos
# beside pick_cube and put_on_plate, in parallel, one thread each -> checkpoints/<checkpoint>_<shift>.
finetune() {
  local scene=$1 pair family start
  shift
  local data=${REPLAY-.cache/demos/pick_cube,.cache/demos/put_on_plate},.cache/demos/move_near_$scene
  for pair in ${FROM-$@}; do
    family=${pair%%:*} start=${pair#*:}
    [ -f "$(ckpt "${start}_$scene")/model.safetensors" ] ||
      pcd train --family "$family" --init "$(ckpt "$start")" --demos "$data" --out "$(ckpt "${start}_$scene")" \
        --steps "${STEPS:-3000}" --lr 5e-4 --seed 0 --threads "${THREADS:-1}" &
  done
  wait
}
# attempt 8: start from the policies that already read the objects (diffusion_multitask; the flow
# policy of attempt 2) and fine-tune them on the decoy scenes of attempt 3 beside the other two tasks'
# demos: on a decoy scene, reading the objects leaves two candidate targets and only the marker says
# which, so the cue is no longer redundant with the object. Run as ATTEMPTS=decoy FINETUNE=1 (the
# decoy demos come from attempt 3's recording); the listed fine-tunes run in parallel, one thread each
# (FROM="ar:ar_multitask" runs one; the token policy reads the objects least, section 1).
if [ "${FINETUNE:-0}" = 1 ]; then
  finetune decoy diffusion:diffusion_multitask flow:flow_multitask500 ar:ar_multitask
fi
# attempt 9: scenes where the target is hard to read and the cue easy (scenes.py, "faint"): the place
# target in a colour close to the table's, the marker a large beacon, right in 80%. 400 demos, then the
# object-reading policies fine-tuned on them beside the other two tasks, as in attempt 8 (in parallel,
# one thread each). Run as ATTEMPTS= FAINT=1.
if [ "${FAINT:-0}" = 1 ]; then
  pcd record --task move_near --shift faint --episodes "${EPISODES:-400}" --workers "${WORKERS:-2}"
  finetune faint diffusion:diffusion_multitask flow:flow_multitask500
fi
# attempt 10: attempt 9's faint target and beacon in the wide layout (no layout prior: the carry
# direction has to come from the image), diffusion_multitask fine-tuned as in attempt 9 (the flow
# policy's fine-tune was stopped to give the CPU to a sweep; FROM=flow:flow_multitask500 runs it). Run
# as ATTEMPTS= WIDE_FAINT=1.
if [ "${WIDE_FAINT:-0}" = 1 ]; then
  pcd record --task move_near --shift wide_faint --episodes "${EPISODES:-400}" --workers "${WORKERS:-2}"
  finetune wide_faint diffusion:diffusion_multitask
fi
# attempt 11: the target in full colour but hidden from the image in half of the episodes, the beacon
# right in 80% (scenes.py, "occluded"), so that the beacon is needed when the target is hidden and the
# target worth reading when shown. 400 seeds, and the three object-reading policies (the token policy
# too: it reads the plate on put_on_plate) fine-tuned beside 200 demos each of pick_cube and
# put_on_plate (the first 200 seeds, in their own folders, so that a longer recording of those tasks
# does not change this attempt's data). Run as ATTEMPTS= OCCLUDED=1.
if [ "${OCCLUDED:-0}" = 1 ]; then
  for task in pick_cube put_on_plate; do
    pcd record --task "$task" --episodes 200 --out ".cache/demos/${task}_200" --workers "${WORKERS:-2}"
  done
  pcd record --task move_near --shift occluded --episodes "${EPISODES:-400}" --workers "${WORKERS:-2}"
  REPLAY=.cache/demos/pick_cube_200,.cache/demos/put_on_plate_200 \
    finetune occluded diffusion:diffusion_multitask flow:flow_multitask500 ar:ar_multitask
fi
# attempt 12: attempt 11's data, the diffusion family trained from scratch (4,000 steps, as the shipped
# diffusion_multitask, which read the objects on its three-task data): the fine-tune of attempt 11 kept
# its starting policy's reading of the target and did not pick up the beacon. Run as ATTEMPTS= SCRATCH=1
# after attempt 11's recording.
if [ "${SCRATCH:-0}" = 1 ]; then
  [ -f experiments/cue_attempts/checkpoints/diffusion_occluded/model.safetensors ] ||
    pcd train --family diffusion --demos .cache/demos/pick_cube_200,.cache/demos/put_on_plate_200,.cache/demos/move_near_occluded \
      --out experiments/cue_attempts/checkpoints/diffusion_occluded --steps "${STEPS:-4000}" --seed 0 --threads "${THREADS:-1}"
fi
# attempt 13: attempt 11's tuned diffusion policy, fine-tuned 6,000 steps more on the same data (it read
# the target and not the beacon after 3,000). Run as ATTEMPTS= LONGER=1 after attempt 11.
if [ "${LONGER:-0}" = 1 ]; then
  [ -f checkpoints/diffusion_multitask_occluded9k/model.safetensors ] ||
    pcd train --family diffusion --init experiments/cue_attempts/checkpoints/diffusion_multitask_occluded \
      --demos .cache/demos/pick_cube_200,.cache/demos/put_on_plate_200,.cache/demos/move_near_occluded \
      --out checkpoints/diffusion_multitask_occluded9k --steps 6000 --lr 5e-4 --seed 0 --threads "${THREADS:-1}"
fi
# attempt 14: attempt 11's occluded scenes in the wide layout (scenes.py, "wide_occluded"): in the plain
# layout the mean carry explained most of the action (R² 0.8 from the intercepts alone), so a hidden
# target cost the policy little and the beacon was not learned; in the wide layout the beacon is the only
# evidence left when the target is hidden. 400 seeds, diffusion_multitask fine-tuned beside attempt 11's
# 200 + 200 demos of the other tasks, as in attempts 10 and 11. Run as ATTEMPTS= WIDE_OCCLUDED=1 after
# attempt 11's recording.
if [ "${WIDE_OCCLUDED:-0}" = 1 ]; then
  pcd record --task move_near --shift wide_occluded --episodes "${EPISODES:-400}" --workers "${WORKERS:-2}"
  REPLAY=.cache/demos/pick_cube_200,.cache/demos/put_on_plate_200 finetune wide_occluded diffusion:diffusion_multitask
fi
# attempt 15: attempt 11's data, the diffusion head on a SigLIP ViT encoder (`--encoder vit`, the flow
# family's kind of vision tower) from fresh weights, 6,000 steps: after attempts 3-14 no diffusion policy
# (spatial-softmax CNN) followed a cue, while the flow family (ViT) followed the beacon on the same
# scenes. Run as ATTEMPTS= VIT=1 after attempt 11's recording.
if [ "${VIT:-0}" = 1 ]; then
  [ -f experiments/cue_attempts/checkpoints/diffusion_vit_occluded/model.safetensors ] ||
    pcd train --family diffusion --encoder vit \
      --demos .cache/demos/pick_cube_200,.cache/demos/put_on_plate_200,.cache/demos/move_near_occluded \
      --out experiments/cue_attempts/checkpoints/diffusion_vit_occluded --steps "${STEPS:-6000}" --seed 0 --threads "${THREADS:-1}"
fi
# attempts 16 and 17: the ViT-encoder diffusion policy (attempt 15 read the target from scratch, as the
# CNN did not) on attempt 14's wide occluded scenes, where a hidden target leaves only the beacon:
# attempt 16 fine-tunes attempt 15's policy (3,000 steps at lr 5e-4), attempt 17 trains the same
# architecture from fresh weights on the wide data (6,000 steps), in parallel, one thread each. Run as
# ATTEMPTS= VIT_WIDE=1 after attempts 14 and 15.
if [ "${VIT_WIDE:-0}" = 1 ]; then
  REPLAY=.cache/demos/pick_cube_200,.cache/demos/put_on_plate_200 \
    finetune wide_occluded diffusion:diffusion_vit_occluded &
  [ -f experiments/cue_attempts/checkpoints/diffusion_vit_wide_occluded/model.safetensors ] ||
    pcd train --family diffusion --encoder vit \
      --demos .cache/demos/pick_cube_200,.cache/demos/put_on_plate_200,.cache/demos/move_near_wide_occluded \
      --out experiments/cue_attempts/checkpoints/diffusion_vit_wide_occluded --steps "${STEPS:-6000}" --seed 0 --threads "${THREADS:-1}" &
  wait
fi
# attempt 18: attempt 17's recipe (the ViT-encoder diffusion policy from fresh weights) on three times
# the wide occluded data: 1,200 seeds (the flow family began to read objects at about 1,500 demos in all;
# attempt 14's 400 seeds are the first 400 of these), 8,000 steps. Run as ATTEMPTS= VIT_WIDE_MORE=1.
if [ "${VIT_WIDE_MORE:-0}" = 1 ]; then
  pcd record --task move_near --shift wide_occluded --episodes 1200 --out .cache/demos/move_near_wide_occluded_1200 \
    --workers "${WORKERS:-2}"
  [ -f experiments/cue_attempts/checkpoints/diffusion_vit_wide_occluded1200/model.safetensors ] ||
    pcd train --family diffusion --encoder vit \
      --demos .cache/demos/pick_cube_200,.cache/demos/put_on_plate_200,.cache/demos/move_near_wide_occluded_1200 \
      --out experiments/cue_attempts/checkpoints/diffusion_vit_wide_occluded1200 --steps "${STEPS:-8000}" --seed 0 --threads "${THREADS:-1}"
fi
# attempt 19: attempt 11's recipe (diffusion_multitask fine-tuned 3,000 steps beside 200 + 200 demos of
# the other tasks) on scenes that hide the target in 80% of the episodes (scenes.py, "mostly_occluded"):
# in attempt 11 half the scenes showed the target, and the policy read it and never the beacon; here the
# beacon is the better evidence in most scenes. Run as ATTEMPTS= MOSTLY_OCCLUDED=1.
if [ "${MOSTLY_OCCLUDED:-0}" = 1 ]; then
  pcd record --task move_near --shift mostly_occluded --episodes "${EPISODES:-400}" --workers "${WORKERS:-2}"
  REPLAY=.cache/demos/pick_cube_200,.cache/demos/put_on_plate_200 finetune mostly_occluded diffusion:diffusion_multitask
fi
# attempt 20: the denoiser's target. After attempts 3-19 no diffusion policy followed the beacon at the
# carry's first frame, while the flow family did. Written as an error on the clean chunk, the epsilon loss
# weighs each noise level by its signal-to-noise ratio, near 0 where the carry direction is decided;
# `--prediction sample` weighs every level alike. Attempt 12's run (attempt 11's data, fresh weights,
# 4,000 steps) with only the target changed, so the two differ in that alone. Run as ATTEMPTS= SAMPLE=1.
if [ "${SAMPLE:-0}" = 1 ]; then
  [ -f experiments/cue_attempts/checkpoints/diffusion_occluded_x0/model.safetensors ] ||
    pcd train --family diffusion --prediction sample \
      --demos .cache/demos/pick_cube_200,.cache/demos/put_on_plate_200,.cache/demos/move_near_occluded \
      --out experiments/cue_attempts/checkpoints/diffusion_occluded_x0 --steps "${STEPS:-4000}" --seed 0 --threads "${THREADS:-1}"
fi
# attempt 21: the token family. Its shipped policy reads the plate on put_on_plate (the one task where
# it reads a target) and the marker weakly: both weights at the carry's first frame, the marker's gone
# when steps 27-30 are pooled (+0.02 [-0.01, +0.05]). Attempt 11's recipe moved to put_on_plate: the
# plate hidden from the image in half of the episodes, the marker a beacon right in 80% (scenes.py,
# "occluded"), 400 seeds, ar_multitask fine-tuned 3,000 steps at lr 5e-4 beside pick_cube's 200 demos
# (move_near left out: the token policy reads nothing there, section 1). Run as ATTEMPTS= TOKEN_PLATE=1.
if [ "${TOKEN_PLATE:-0}" = 1 ]; then
  pcd record --task pick_cube --episodes 200 --out .cache/demos/pick_cube_200 --workers "${WORKERS:-2}"
  pcd record --task put_on_plate --shift occluded --episodes "${EPISODES:-400}" --workers "${WORKERS:-2}"
  [ -f experiments/cue_attempts/checkpoints/ar_multitask_plate_occluded/model.safetensors ] ||
    pcd train --family ar --init checkpoints/ar_multitask --demos .cache/demos/pick_cube_200,.cache/demos/put_on_plate_occluded \
      --out experiments/cue_attempts/checkpoints/ar_multitask_plate_occluded --steps "${STEPS:-3000}" --lr 5e-4 --seed 0 --threads "${THREADS:-1}"
fi
