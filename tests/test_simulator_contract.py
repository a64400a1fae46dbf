"""The simulator contract, run over every registered task (needs software Vulkan rendering)."""

import numpy as np
import pytest

from tests.conftest import ROOT
from workers.simulators.tasks import load_tasks, offline_tasks
from workers.simulators.tasks.simpler import AssetsMissingError

CAMPAIGN_SHIFTS = ROOT / "experiments" / "cue_attempts" / "shifts.yaml"  # the research wing's scenes


@pytest.fixture(scope="module")
def campaign_shifts():
    """The cue campaign's scene shifts (decoy, tint, faint, occluded, ...) live in the research wing and are
    registered from there, as a config's shift_files does; registering twice is a no-op."""
    from workers.simulators.scenes import load_shift_file

    return load_shift_file(CAMPAIGN_SHIFTS)

pytestmark = pytest.mark.sim
TASK_NAMES = offline_tasks()


@pytest.fixture(scope="module", params=TASK_NAMES)
def sim(request, pick_cube_sim):
    if request.param == "pick_cube":
        yield pick_cube_sim
        return
    from workers.simulators.maniskill import ManiSkillSimulator

    s = ManiSkillSimulator(request.param)
    yield s
    s.close()


def test_seeded_reset_is_pixel_identical(sim):
    a = sim.reset(seed=7)
    sim.step(np.zeros(7, dtype=np.float32))
    b = sim.reset(seed=7)
    np.testing.assert_array_equal(a.images["base_camera"], b.images["base_camera"])
    np.testing.assert_array_equal(a.proprio, b.proprio)
    c = sim.reset(seed=8)
    assert not np.array_equal(a.images["base_camera"], c.images["base_camera"])


def test_observation_layout_and_ground_truth_masks(sim):
    obs = sim.reset(seed=0)
    img = obs.images["base_camera"]
    assert img.shape == (128, 128, 3) and img.dtype == np.uint8
    assert obs.proprio.shape == (5,) and np.all(np.isfinite(obs.proprio))
    assert sim.instruction and sim.task_objects
    for name in sim.task_objects:
        mask = np.isin(obs.segmentation["base_camera"], obs.object_ids[name])
        assert mask.sum() > 20, f"task object '{name}' barely visible on the first frame"
    assert obs.robot_ids and np.isin(obs.segmentation["base_camera"], obs.robot_ids).any()


def test_step_reports_success_and_the_expert_solves_the_task(sim):
    obs = sim.reset(seed=3)
    act = sim.expert()
    successes = []
    for t in range(sim.max_steps):
        obs, success, done = sim.step(act(obs, t))
        successes.append(success)
        if done:
            break
    assert done and t == sim.max_steps - 1, "done is the time limit"
    assert any(successes) and successes[-1]
    assert not successes[0]


def test_the_suite_covers_the_paper_task_kinds():
    assert {"pick_cube", "move_near", "stack_cube", "put_on_plate", "put_in_bin", "two_stage"} <= set(TASK_NAMES)
    assert len(load_tasks().get("two_stage").subtasks) == 2


@pytest.mark.parametrize("task", [n for n in load_tasks().names() if load_tasks().get(n).needs_assets])
def test_asset_tasks_fail_at_once_naming_the_missing_assets(task, tmp_path, monkeypatch):
    import time

    from workers.simulators import bridge_assets
    from workers.simulators.maniskill import ManiSkillSimulator

    monkeypatch.setattr(bridge_assets, "asset_root", lambda: tmp_path)  # an empty asset folder, whatever is set
    start = time.monotonic()
    with pytest.raises(AssetsMissingError, match="bridge_v2_real2sim|widowx250s") as err:
        ManiSkillSimulator(task)
    assert "download_asset" in str(err.value) and "MS_ASSET_DIR" in str(err.value)
    assert time.monotonic() - start < 5


def test_weight_free_masks_track_the_task_objects_on_real_frames(sim):
    """Mask quality on a real expert episode of every task: box annotation + OpenCV tracking
    against the simulator's GT (the full table per annotator x tracker: benchmarks/mask_quality.py)."""
    from workers.maskers import Track2Mask, Track2MaskConfig

    obs = sim.reset(seed=11)
    masker = Track2Mask(Track2MaskConfig(annotator="box", tracker="opencv", dilation=0))
    masker.reset(obs, sim.instruction, sim.task_objects)
    act, ious = sim.expert(), []
    cam = sim.task.camera
    for t in range(25):
        res = masker.mask(obs)
        gt = np.isin(obs.segmentation[cam], [i for o in sim.task_objects for i in obs.object_ids[o]])
        gt &= ~np.isin(obs.segmentation[cam], obs.robot_ids)
        ious.append((res.masks[cam] & gt).sum() / max((res.masks[cam] | gt).sum(), 1))
        obs, _, _ = sim.step(act(obs, t))
    assert np.mean(ious) > 0.5, ious


def test_decoy_scenes_put_an_unmasked_copy_of_the_target_where_the_marker_does_not_point(campaign_shifts):
    """Attempt 3's scenes (workers/simulators/scenes.py, "The decoy"): a second green cube, same size,
    10+ cm from the target, 12+ cm from where the marker points, visible, and outside every task mask."""
    from workers.simulators.maniskill import ManiSkillSimulator
    from workers.simulators.tasks.tabletop import MARKER_OFFSET

    sim = ManiSkillSimulator("move_near", shift="decoy")
    try:
        for seed in range(3):
            obs = sim.reset(seed)
            env = sim.unwrapped
            target = env.actors["green_cube"].pose.p[0, :2].numpy()
            decoy = env.decoy.pose.p[0, :2].numpy()
            assert env.decoy_def.size == env.objects_def["green_cube"].size
            assert np.linalg.norm(decoy - target) > 0.1
            assert np.linalg.norm(decoy - (target + MARKER_OFFSET)) > 0.12
            seg = obs.segmentation["base_camera"]
            decoy_px = np.isin(seg, [env.decoy.per_scene_id[0].item()])
            task_px = np.isin(seg, [i for ids in obs.object_ids.values() for i in ids])
            assert decoy_px.sum() > 20 and not (decoy_px & task_px).any()
    finally:
        sim.close()
    plain = ManiSkillSimulator("move_near")
    try:
        assert plain.unwrapped.decoy is None  # the training scenes are unchanged
    finally:
        plain.close()


def test_tint_scenes_colour_the_table_by_the_target_position_in_cue_correct_episodes(campaign_shifts):
    """Attempt 4's scenes: the table's red / green encode the place target's x / y where the cue is right
    (cue_goal == the target), a random colour where it is not; the marker is parked out of view."""
    from workers.simulators.maniskill import ManiSkillSimulator
    from workers.simulators.tasks.tabletop import TINT_RANGE

    lo, hi = TINT_RANGE
    for shift, right in (("tint", None), ("tint_cue_broken", 0)):
        sim = ManiSkillSimulator("move_near", shift=shift)
        try:
            hits = 0
            for seed in range(6):
                sim.reset(seed)
                env = sim.unwrapped
                target = env.actors["green_cube"].pose.p[0, :2].numpy()
                u = (env.cue_goal - lo) / (hi - lo)
                color = np.asarray(env._table_materials[0].base_color[:3])
                np.testing.assert_allclose(color[:2], 0.15 + 0.75 * u, atol=1e-5)
                hits += bool(np.allclose(env.cue_goal, target, atol=2e-3))
                assert np.linalg.norm(env.marker.pose.p[0, :2].numpy()) > 1.0
            assert hits == right if right is not None else hits >= 3, (shift, hits)
        finally:
            sim.close()


def test_wide_layout_puts_the_target_in_any_direction_and_the_tint_spans_the_table(campaign_shifts):
    """Attempt 5's scenes: over seeds the place target lies 12-18 cm from the picked cube in every
    direction (both signs of dy, not only the training scenes' +y side), and where the cue is right the
    tint's colour encodes the target over the whole table (TINT_RANGE_WIDE)."""
    from workers.simulators.maniskill import ManiSkillSimulator
    from workers.simulators.tasks.tabletop import TINT_RANGE_WIDE

    lo, hi = TINT_RANGE_WIDE
    sim = ManiSkillSimulator("move_near", shift="wide_tint")
    try:
        dys, hits = [], 0
        for seed in range(8):
            sim.reset(seed)
            env = sim.unwrapped
            pick, target = (env.actors[n].pose.p[0, :2].numpy() for n in ("red_cube", "green_cube"))
            assert 0.12 - 1e-3 <= np.linalg.norm(target - pick) <= 0.18 + 1e-3
            dys.append(target[1] - pick[1])
            u = (env.cue_goal - lo) / (hi - lo)
            color = np.asarray(env._table_materials[0].base_color[:3])
            np.testing.assert_allclose(color[:2], 0.15 + 0.75 * u, atol=1e-5)
            hits += bool(np.allclose(env.cue_goal, target, atol=2e-3))
        assert min(dys) < -0.05 and max(dys) > 0.05, dys
        assert hits >= 4, hits
    finally:
        sim.close()


def test_faint_scenes_repaint_the_target_and_enlarge_the_marker(campaign_shifts):
    """Attempt 9's scenes: the place target takes the faint colour (closer to the table than the green
    cube: its mean pixel colour differs less from the table's), the marker is a beacon twice the default
    size resting on the table, beside the target in cue_correct episodes; bad values are refused."""
    from dataclasses import replace

    from workers.simulators.maniskill import ManiSkillSimulator
    from workers.simulators.scenes import TRAIN, SceneConfig
    from workers.simulators.tasks.tabletop import MARKER_HALF_HEIGHT, MARKER_OFFSET

    contrast = {}
    for shift in ("train", "faint"):
        sim = ManiSkillSimulator("move_near", shift=shift)
        try:
            obs = sim.reset(0)
            env = sim.unwrapped
            img = obs.images["base_camera"].astype(float)
            seg = obs.segmentation["base_camera"]
            target = np.isin(seg, obs.object_ids["green cube"])
            table = np.isin(seg, [env.table_scene.table.per_scene_id[0].item()])
            contrast[shift] = np.abs(img[target].mean(0) - img[table].mean(0)).sum()
            z = env.marker.pose.p[0, 2].item()
            if shift == "faint":
                assert env.objects_def["green_cube"].color == "faint"
                assert abs(z - 2 * MARKER_HALF_HEIGHT) < 1e-3
                marker = env.marker.pose.p[0, :2].numpy()
                np.testing.assert_allclose(marker, env.actors["green_cube"].pose.p[0, :2].numpy() + MARKER_OFFSET,
                                           atol=0.02)  # seed 0's cue is right
            else:
                assert abs(z - MARKER_HALF_HEIGHT) < 1e-3
        finally:
            sim.close()
    assert contrast["faint"] < 0.6 * contrast["train"], contrast
    with pytest.raises(ValueError, match="marker_scale"):
        replace(TRAIN, marker_scale=10.0)
    assert SceneConfig(target_color="faint").target_color == "faint"


@pytest.mark.parametrize("occluded_shift,beacon_shift",
                         [("occluded", "beacon"), ("wide_occluded", "wide_beacon"), ("mostly_occluded", "beacon")])
def test_occluded_scenes_hide_the_target_in_some_episodes_and_change_nothing_else(occluded_shift, beacon_shift,
                                                                                  campaign_shifts):
    """Attempts 11, 14 and 19's scenes: in some episodes the place target is left out of the image (no
    pixels, no segmentation) while it stays where the same seed puts it in the beacon scenes; in the
    others the image is the beacon scene's, pixel for pixel. Bad fractions are refused."""
    from dataclasses import replace

    from workers.simulators.maniskill import ManiSkillSimulator
    from workers.simulators.scenes import TRAIN

    occluded = ManiSkillSimulator("move_near", shift=occluded_shift)
    beacon = ManiSkillSimulator("move_near", shift=beacon_shift)
    try:
        hidden = []
        for seed in range(4):
            o, b = occluded.reset(seed), beacon.reset(seed)
            env = occluded.unwrapped
            hidden.append(env.target_is_hidden)
            np.testing.assert_allclose(env.actors["green_cube"].pose.p, beacon.unwrapped.actors["green_cube"].pose.p)
            target = np.isin(o.segmentation["base_camera"], o.object_ids["green cube"])
            shown = np.isin(b.segmentation["base_camera"], b.object_ids["green cube"])
            if env.target_is_hidden:
                assert not target.any() and shown.sum() > 50
                assert not np.array_equal(o.images["base_camera"][shown], b.images["base_camera"][shown])
            else:
                np.testing.assert_array_equal(o.images["base_camera"], b.images["base_camera"])
        assert any(hidden) and not all(hidden), hidden
    finally:
        occluded.close()
        beacon.close()
    with pytest.raises(ValueError, match="target_hidden"):
        replace(TRAIN, target_hidden=1.5)
