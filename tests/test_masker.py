"""Track2Mask stages: objects from instructions, annotators, trackers, inpainters, post-processing."""

import numpy as np
import pytest
import torch

from workers.maskers import ANNOTATORS, INPAINTERS, MASKERS, TRACKERS, Track2Mask, Track2MaskConfig
from workers.maskers.objects import NoTemplateError, current_subtask, objects_from_instruction
from workers.maskers.post import StrategyState, dilate, exclude_fraction
from workers.simulators.base import Observation


def toy_obs(shift=0, gripper=0.08):
    seg = np.zeros((48, 48), dtype=np.int32)
    seg[10 + shift : 16 + shift, 10 + shift : 16 + shift] = 5  # the red object
    seg[10:16, 30:34] = 9  # a robot link
    seg[30:38, 30:38] = 6  # a green object
    img = np.full((48, 48, 3), 100, dtype=np.uint8)
    img[seg == 5] = (230, 20, 20)
    img[seg == 6] = (20, 200, 40)
    return Observation(
        images={"cam": img},
        proprio=np.array([0, 0, 0, gripper, 0], np.float32),
        step=shift,
        segmentation={"cam": seg},
        object_ids={"red cube": (5,), "green cube": (6,)},
        robot_ids=(9,),
    )


def run(cfg, frames, objects=("red cube",), instruction="pick up the red cube"):
    masker = Track2Mask(cfg)
    masker.reset(frames[0], instruction, objects)
    return [masker.mask(f) for f in frames]


def test_objects_and_subtasks_come_from_the_instruction():
    assert objects_from_instruction("move the red cube near the green cube") == ("red cube", "green cube")
    assert objects_from_instruction("open the top drawer") == ("top drawer",)
    two = "put the red cube on the white plate, then put the blue cube in the brown bin"
    assert current_subtask(two, 0) == ("red cube", "white plate") and current_subtask(two, 5) == (
        "blue cube",
        "brown bin",
    )
    with pytest.raises(NoTemplateError, match="known forms"):
        objects_from_instruction("dance")


def test_every_offline_task_names_its_objects_in_its_instruction():
    from workers.simulators.tasks import load_tasks, offline_tasks

    for name in offline_tasks():
        task = load_tasks().get(name)
        assert objects_from_instruction(task.instruction) == task.task_objects, name


def test_gt_mask_is_dilated_excludes_the_robot_and_inpaints_only_inside():
    obs = toy_obs()
    [res] = run(Track2MaskConfig(dilation=2), [obs])
    mask = res.masks["cam"]
    assert res.ok and mask[10:16, 10:16].all() and mask[8, 12] and not mask[4, 4]
    assert not mask[obs.segmentation["cam"] == 9].any()  # robot pixels are never masked
    out = res.masked.images["cam"]
    np.testing.assert_array_equal(out[~mask], obs.images["cam"][~mask])
    assert (out[10:16, 10:16, 0] < 200).all(), "the red object should be painted over"
    assert {"track_ms", "post_ms", "inpaint_ms", "annotate_ms"} <= set(res.timings)


@pytest.mark.parametrize("annotator", ["point", "box", "color_detector"])
@pytest.mark.parametrize("tracker", ["gt", "opencv"])
def test_annotator_and_tracker_pairs_follow_a_moving_object(annotator, tracker):
    frames = [toy_obs(shift=s) for s in (0, 1, 2, 3, 4)]
    results = run(Track2MaskConfig(annotator=annotator, tracker=tracker, dilation=0), frames)
    for frame, res in zip(frames, results, strict=True):
        gt = frame.segmentation["cam"] == 5
        iou = (res.masks["cam"] & gt).sum() / (res.masks["cam"] | gt).sum()
        assert res.ok and iou > 0.5, (annotator, tracker, frame.step, iou)


def test_an_object_the_annotator_cannot_find_is_flagged_every_step_not_a_crash():
    frames = [toy_obs(), toy_obs(1)]
    results = run(
        Track2MaskConfig(annotator="color_detector", tracker="opencv"),
        frames,
        objects=("blue cube",),
        instruction="pick up the blue cube",
    )
    assert [r.ok for r in results] == [False, False]
    np.testing.assert_array_equal(results[1].masked.images["cam"], frames[1].images["cam"])


def test_beta_cut_drops_a_contiguous_fraction_and_random_drops_the_same_count():
    mask = np.zeros((40, 40), bool)
    mask[10:30, 10:30] = True
    cut = exclude_fraction(mask, 0.4, "cut", direction=0.0, rng=np.random.default_rng(0))
    assert cut.sum() == 400 - 160 and not cut[10:30, 10:18].any() and cut[10:30, 18:30].all()
    rnd = exclude_fraction(mask, 0.4, "random", 0.0, np.random.default_rng(0))
    assert rnd.sum() == 240 and not (rnd & ~mask).any()
    assert exclude_fraction(mask, 0.0, "cut", 0.0, None) is mask


def test_strategies_switch_on_grasp_and_on_release():
    s = StrategyState("first_then_second", ("a", "b"))
    assert s.active() == ("a",)
    s.update(0.04)  # the gripper closes on something
    assert s.active() == ("b",)
    sub = StrategyState("subtask", ("a", "b", "c", "d"), (("a", "b"), ("c", "d")))
    sub.update(0.08)
    assert sub.active() == ("a", "b")
    sub.update(0.04)
    sub.update(0.08)  # grasp, then release: the next sub-task
    assert sub.active() == ("c", "d")
    for strategy, want in [("all", ("a", "b")), ("first", ("a",)), ("second", ("b",))]:
        assert StrategyState(strategy, ("a", "b")).active() == want
    with pytest.raises(ValueError, match="two objects"):
        StrategyState("second", ("a",))


def test_multi_object_masking_through_the_pipeline():
    frames = [toy_obs(gripper=0.08), toy_obs(gripper=0.04)]
    both = run(Track2MaskConfig(strategy="all", dilation=0), frames, ("red cube", "green cube"))
    assert both[0].masks["cam"][32, 32] and both[0].masks["cam"][12, 12]
    switch = run(Track2MaskConfig(strategy="first_then_second", dilation=0), frames, ("red cube", "green cube"))
    assert switch[0].masks["cam"][12, 12] and not switch[0].masks["cam"][32, 32]
    assert switch[1].masks["cam"][32, 32] and not switch[1].masks["cam"][12, 12]


def test_lama_torchscript_is_loaded_and_called(tmp_path):
    """A scripted stand-in with LaMa's calling convention (image, mask) -> image; not LaMa itself."""

    class FillGray(torch.nn.Module):
        def forward(self, image: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
            return image * (1 - mask) + 0.5 * mask

    path = tmp_path / "stand_in_lama.pt"
    torch.jit.script(FillGray()).save(str(path))
    obs = toy_obs()
    [res] = run(Track2MaskConfig(inpainter="lama", inpainter_options={"lama_path": str(path)}, dilation=0), [obs])
    out = res.masked.images["cam"]
    assert (out[obs.segmentation["cam"] == 5] == 128).all()
    np.testing.assert_array_equal(out[obs.segmentation["cam"] != 5], obs.images["cam"][obs.segmentation["cam"] != 5])
    with pytest.raises(FileNotFoundError, match="lama_path"):
        INPAINTERS.get("lama")(lama_path=str(tmp_path / "missing.pt"))


def test_sam2_tracker_code_path_with_random_weights(tmp_path):
    """Random weights the test builds and saves (SAM2's checkpoint format): exercises loading,
    prompting and streaming; the masks themselves are meaningless."""
    from sam2.build_sam import build_sam2_video_predictor

    torch.manual_seed(0)
    model = build_sam2_video_predictor(
        "configs/sam2.1/sam2.1_hiera_t.yaml",
        ckpt_path=None,
        device="cpu",
        hydra_overrides_extra=["++model.image_size=256"],
    )
    ckpt = tmp_path / "sam2_random.pt"
    torch.save({"model": model.state_dict()}, ckpt)
    tracker = TRACKERS.get("sam2")(checkpoint=str(ckpt), image_size=256)
    frames = [toy_obs(shift=s) for s in range(3)]
    from workers.maskers.annotators import Annotation

    tracker.reset(
        frames[0],
        "cam",
        {"red cube": Annotation(box=(10, 10, 15, 15)), "green cube": Annotation(points=np.array([[33.0, 33.0]]))},
    )
    for f in frames:
        out = tracker.track(f)
        assert set(out) == {"red cube", "green cube"} and out["red cube"].shape == (48, 48)
    with pytest.raises(FileNotFoundError, match="needs a local SAM2 checkpoint"):
        TRACKERS.get("sam2")()


def test_registries_and_config_errors_name_the_choices():
    assert {"gt", "point", "box", "color_detector", "grounding_dino"} <= set(ANNOTATORS.names())
    assert {"gt", "opencv", "sam2"} <= set(TRACKERS.names()) and {"telea", "ns", "lama"} <= set(INPAINTERS.names())
    with pytest.raises(KeyError, match="did you mean 'telea'"):
        Track2MaskConfig(inpainter="tela")
    with pytest.raises(ValueError, match="beta"):
        Track2MaskConfig(beta=1.0)
    assert isinstance(MASKERS.get("track2mask")(annotator="box"), Track2Mask)
    m = np.zeros((5, 5), bool)
    m[2, 2] = True
    np.testing.assert_array_equal(dilate(m, 0), m)


@pytest.mark.sim
def test_gt_masker_removes_the_cube_on_a_real_frame(pick_cube_sim):
    obs = pick_cube_sim.reset(seed=0)
    masker = Track2Mask()
    masker.reset(obs, pick_cube_sim.instruction, pick_cube_sim.task_objects)
    res = masker.mask(obs)
    cube = np.isin(obs.segmentation["base_camera"], obs.object_ids["red cube"])
    assert res.ok and res.masks["base_camera"][cube].all()
    img, out = obs.images["base_camera"].astype(int), res.masked.images["base_camera"].astype(int)
    redness = lambda im: (im[..., 0] - im[..., 1:].mean(-1))[cube].mean()  # noqa: E731
    assert redness(out) < 0.5 * redness(img)
