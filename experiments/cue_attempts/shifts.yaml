# The research record's scene shifts (README.md here tells why each exists), registered by the configs
# of this folder through `shift_files: [experiments/cue_attempts/shifts.yaml]`. Each row changes the
# named factors of the training scenes (workers/simulators/scenes.py, SceneConfig).
decoy:
  what: "attempt 3: a copy of the place target lies 10+ cm from it; only the marker tells them apart"
  factors: {decoy: true}
decoy_cue_broken:
  what: "the decoy scenes with the marker placed at random"
  factors: {decoy: true, cue_correct: 0.0}
tint:
  what: "attempt 4: the table's flat colour encodes the place target's xy (the cue), right in 80%"
  factors: {cue_kind: tint}
tint_cue_broken:
  what: "the tint scenes with the colour drawn at random"
  factors: {cue_kind: tint, cue_correct: 0.0}
wide_tint:
  what: "attempt 5: the tint cue, and the target in any direction from the picked object"
  factors: {cue_kind: tint, spatial: wide}
wide_tint_cue_broken:
  what: "the wide tint scenes with the colour drawn at random"
  factors: {cue_kind: tint, spatial: wide, cue_correct: 0.0}
faint:
  what: "attempt 9: the place target close to the table's colour, the marker a beacon"
  factors: {target_color: faint, marker_scale: 2.0}
faint_cue_broken:
  what: "the faint scenes with the beacon placed at random"
  factors: {target_color: faint, marker_scale: 2.0, cue_correct: 0.0}
occluded:
  what: "attempt 11: the place target left out of the image in half of the episodes, the beacon"
  factors: {target_hidden: 0.5, marker_scale: 2.0}
occluded_cue_broken:
  what: "the occluded scenes with the beacon placed at random"
  factors: {target_hidden: 0.5, marker_scale: 2.0, cue_correct: 0.0}
hidden_cue_broken:
  what: "the place target never in the image, the beacon placed at random"
  factors: {target_hidden: 1.0, marker_scale: 2.0, cue_correct: 0.0}
wide_occluded:
  what: "attempt 14: the occluded scenes in the wide layout"
  factors: {target_hidden: 0.5, marker_scale: 2.0, spatial: wide}
wide_beacon:
  what: "the wide layout's beacon, the target always in view (the wide occluded scenes' visible half)"
  factors: {marker_scale: 2.0, spatial: wide}
wide_beacon_cue_broken:
  what: "the wide beacon scenes with the beacon placed at random"
  factors: {marker_scale: 2.0, spatial: wide, cue_correct: 0.0}
mostly_occluded:
  what: "attempt 19: the occluded scenes with the target hidden in 80% of the episodes"
  factors: {target_hidden: 0.8, marker_scale: 2.0}
