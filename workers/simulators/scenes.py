"""Scene factors: the training distribution (with a deliberate spurious cue) and the shifts.

A scene is a frozen ``SceneConfig``. The training distribution is ``SHIFTS["train"]``; every other
entry changes exactly one factor of it, so a shift named in a sweep isolates that factor:

| shift | what changes |
| --- | --- |
| train | nothing: the marker cue is consistent with the target in ``cue_correct`` of episodes |
| cue_broken | the marker is placed at random (the spurious cue carries no information) |
| dim / bright | all lights scaled by 0.35 / 1.8 |
| table_color | the table is a flat colour drawn per episode |
| table_texture | the table gets a procedural checker texture (two random colours, random scale) |
| distractors_few / distractors_many | 2 / 5 extra primitive objects on the table |
| spatial_unseen | the target object lies on the side of the picked object never seen in training |
| camera | the camera eye moves by (5, -6, 4) cm |
| decoy | attempt 3's training scenes: a copy of the place target also lies on its side (below) |
| decoy_cue_broken | the decoy scenes with the marker placed at random |
| tint | attempt 4's training scenes: the cue is the table's colour, which encodes the target's xy (below) |
| tint_cue_broken | the tint scenes with the colour drawn at random |
| wide_tint | attempt 5's training scenes: the tint cue, and the target in any direction from the picked object |
| wide_tint_cue_broken | the wide tint scenes with the colour drawn at random |
| faint | attempt 9's training scenes: the place target in a colour close to the table's, the marker a large beacon |
| faint_cue_broken | the faint scenes with the beacon placed at random |
| wide_faint | attempt 10's training scenes: the faint target and the beacon, in the wide layout |
| wide_faint_cue_broken | the wide faint scenes with the beacon placed at random |
| occluded | attempt 11's training scenes: the place target hidden in half of the episodes, the marker a large beacon |
| beacon | the beacon, the target always in view (the occluded scenes' visible half) |
| beacon_cue_broken | the beacon placed at random, the target always in view |
| wide_occluded | attempt 14's training scenes: the occluded scenes in the wide layout |
| wide_beacon | the wide layout's beacon, the target always in view (the wide occluded scenes' visible half) |
| wide_beacon_cue_broken | the wide beacon scenes with the beacon placed at random |
| mostly_occluded | attempt 19's training scenes: the occluded scenes with the target hidden in 80% of the episodes |

**The spurious cue.** A small yellow cylinder (the "marker", never a task object, never named in
the instruction) sits 9 cm to the side of the target in a fraction ``cue_correct`` of the training
episodes (the rest: anywhere). A policy can learn to go to the marker instead of the object; PCD
masks the *objects*, so the masked image still shows the marker and the contrast removes what the
marker alone explains.

**The decoy (attempt 3).** The shipped policies ignore the marker: the target object is always
visible and always right, so there is nothing for a cue to add. With ``decoy`` a second, identical
target lies 10+ cm from the true one at the same kind of spot, and the marker (beside the true one in
``cue_correct`` of the episodes) is the only thing in the image that tells them apart: a policy
trained on these scenes has to use the object (where to go, precisely) and the cue (which one). The
decoy is not a task object, so PCD's masks never cover it.

**The table tint (attempt 4).** ``cue_kind="tint"`` replaces the marker by a global cue, the kind the
FACTS.md prototype learned at once (there it was always right and the policy ignored the cube): the
table's flat colour encodes the place target's position, red for x and green for y over the table's
target range, in ``cue_correct`` of episodes (else a random colour). A CNN reads a mean colour more
easily than it finds a 2 cm cube, so a policy may lean on it; PCD masks the task objects, not the
table, so p_masked still sees the colour and the contrast removes what the colour alone explains.

**The wide layout (attempt 5).** In every other scene the place target lies 12-18 cm from the picked
object on one side (+y), so a policy can carry the cube roughly right from the layout prior alone
and read little of the image: attempts 3 and 4 came out that way. ``spatial="wide"`` puts the picked
object anywhere near the table's centre and the target in any direction from it, so the carry
direction has to come from the image: from the target object, or from the tint (``wide_tint``, whose
colour range spans the whole table).

**The faint target (attempt 9).** In every scene above the place target is in full view and easy to
find, so a policy that reads it has no use for the cue. ``faint`` makes the target hard to read (its
colour, ``target_color="faint"``, lies close to the wood table's) and the cue easy (``marker_scale=2``: a
yellow beacon twice the marker's radius and height), still right in ``cue_correct`` of the episodes:
the best estimate of where to go now combines the two, and breaking the cue should cost episodes.
``wide_faint`` (attempt 10) does the same in the wide layout, so that the layout prior no longer
tells the policy where to carry the cube and the image has to.

**The occluded target (attempt 11).** In attempts 9 and 10 the faint target was hard to read in every
episode, and the policies took the beacon or nothing. ``occluded`` keeps the target in full colour but
leaves it out of the rendered image in ``target_hidden`` (half) of the episodes (it is still there
physically, and the expert still goes to it), with the beacon right in ``cue_correct`` of them. A
policy then needs the beacon to place the cube when the target is hidden and has reason to read the
target when it is shown, which is the policy PCD is for: with the objects masked out, the masked image
looks like a hidden-target scene, so a policy that learned to follow the beacon there has p_masked
follow it, and the contrast weighs up the target (RESULTS.md, section 2, has which policies did).
``beacon`` / ``beacon_cue_broken`` are the visible half with the beacon right in 80% / placed at random:
where the check probes and the closed-loop comparison runs. ``wide_occluded`` (attempt 14) is the same
in the wide layout: with no layout prior, a hidden target leaves the beacon as the only evidence of
where to carry the cube (in the plain layout the mean carry already explains most of it), and
``wide_beacon`` / ``wide_beacon_cue_broken`` are its visible half. ``mostly_occluded`` (attempt 19)
hides the target in 80% of the episodes (plain layout), so that the beacon, right in 80%, is the
better evidence in most training scenes; its visible fifth are ``beacon`` scenes.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from workers.registry import Registry


@dataclass(frozen=True)
class SceneConfig:
    """Raise ``cue_correct`` toward 1 to make the shortcut stronger (a policy then may ignore the
    object entirely, and PCD has nothing to amplify: see ../shared/FACTS.md)."""

    brightness: float = 1.0
    table: str = "wood"  # wood | color | checker
    distractors: int = 0
    spatial: str = "train"  # train | unseen | wide
    camera_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)  # metres added to the camera eye
    cue: bool = True
    cue_correct: float = 0.8
    decoy: bool = False  # a copy of the first stage's place target, not a task object (see above)
    cue_kind: str = "marker"  # marker | tint (see above)
    target_color: str | None = None  # repaint the first stage's place target (a tabletop COLORS name)
    marker_scale: float = 1.0  # the marker's radius and height, times the default 1.2 cm / 5 cm
    target_hidden: float = 0.0  # the fraction of episodes whose place target is not rendered (see above)

    def __post_init__(self) -> None:
        if not 0.05 <= self.brightness <= 5:
            raise ValueError(f"brightness must lie in [0.05, 5], got {self.brightness}")
        if self.table not in ("wood", "color", "checker"):
            raise ValueError(f"table must be wood, color or checker, got {self.table!r}")
        if not 0 <= self.distractors <= MAX_DISTRACTORS:
            raise ValueError(f"distractors must lie in [0, {MAX_DISTRACTORS}], got {self.distractors}")
        if self.spatial not in ("train", "unseen", "wide"):
            raise ValueError(f"spatial must be train, unseen or wide, got {self.spatial!r}")
        if self.cue_kind not in ("marker", "tint"):
            raise ValueError(f"cue_kind must be marker or tint, got {self.cue_kind!r}")
        if not 0.5 <= self.marker_scale <= 4:
            raise ValueError(f"marker_scale must lie in [0.5, 4], got {self.marker_scale}")
        if not 0 <= self.cue_correct <= 1:
            raise ValueError(f"cue_correct must lie in [0, 1], got {self.cue_correct}")
        if not 0 <= self.target_hidden <= 1:
            raise ValueError(f"target_hidden must lie in [0, 1], got {self.target_hidden}")


MAX_DISTRACTORS = 5
TRAIN = SceneConfig()
SHIFTS: Registry[SceneConfig] = Registry("shift")
for _name, _scene in {
    "train": TRAIN,
    "cue_broken": replace(TRAIN, cue_correct=0.0),
    "dim": replace(TRAIN, brightness=0.35),
    "bright": replace(TRAIN, brightness=1.8),
    "table_color": replace(TRAIN, table="color"),
    "table_texture": replace(TRAIN, table="checker"),
    "distractors_few": replace(TRAIN, distractors=2),
    "distractors_many": replace(TRAIN, distractors=5),
    "spatial_unseen": replace(TRAIN, spatial="unseen"),
    "camera": replace(TRAIN, camera_offset=(0.05, -0.06, 0.04)),
    "decoy": replace(TRAIN, decoy=True),
    "decoy_cue_broken": replace(TRAIN, decoy=True, cue_correct=0.0),
    "tint": replace(TRAIN, cue_kind="tint"),
    "tint_cue_broken": replace(TRAIN, cue_kind="tint", cue_correct=0.0),
    "wide_tint": replace(TRAIN, cue_kind="tint", spatial="wide"),
    "wide_tint_cue_broken": replace(TRAIN, cue_kind="tint", spatial="wide", cue_correct=0.0),
    "faint": replace(TRAIN, target_color="faint", marker_scale=2.0),
    "faint_cue_broken": replace(TRAIN, target_color="faint", marker_scale=2.0, cue_correct=0.0),
    "wide_faint": replace(TRAIN, target_color="faint", marker_scale=2.0, spatial="wide"),
    "wide_faint_cue_broken": replace(TRAIN, target_color="faint", marker_scale=2.0, spatial="wide", cue_correct=0.0),
    "occluded": replace(TRAIN, target_hidden=0.5, marker_scale=2.0),
    "beacon": replace(TRAIN, marker_scale=2.0),
    "beacon_cue_broken": replace(TRAIN, marker_scale=2.0, cue_correct=0.0),
    "wide_occluded": replace(TRAIN, target_hidden=0.5, marker_scale=2.0, spatial="wide"),
    "mostly_occluded": replace(TRAIN, target_hidden=0.8, marker_scale=2.0),
    "occluded_cue_broken": replace(TRAIN, target_hidden=0.5, marker_scale=2.0, cue_correct=0.0),
    "hidden_cue_broken": replace(TRAIN, target_hidden=1.0, marker_scale=2.0, cue_correct=0.0),
    "wide_beacon": replace(TRAIN, marker_scale=2.0, spatial="wide"),
    "wide_beacon_cue_broken": replace(TRAIN, marker_scale=2.0, spatial="wide", cue_correct=0.0),
}.items():
    SHIFTS.register(_name)(_scene)
