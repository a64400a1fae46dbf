"""The GT masker: dilation, the robot never masked, inpainting inside the mask only, failure flag."""

import numpy as np
import pytest

from workers.maskers import MASKERS
from workers.maskers.gt import GTMasker, GTMaskerConfig, dilate
from workers.simulators.base import Observation


def toy_obs():
    seg = np.zeros((32, 32), dtype=np.int32)
    seg[10:16, 10:16] = 5  # the object
    seg[10:16, 16:20] = 9  # a robot link right beside it
    img = np.full((32, 32, 3), 100, dtype=np.uint8)
    img[seg == 5] = (255, 0, 0)
    return Observation(images={"cam": img}, proprio=np.zeros(5, np.float32), step=0,
                       segmentation={"cam": seg}, object_ids={"red cube": (5,)}, robot_ids=(9,))


def test_mask_is_dilated_excludes_the_robot_and_inpaints_only_inside():
    obs = toy_obs()
    masker = GTMasker(GTMaskerConfig(dilation=2))
    masker.reset(obs, "pick up the red cube", ("red cube",))
    res = masker.mask(obs)
    mask = res.masks["cam"]
    assert res.ok
    assert mask[10:16, 10:16].all() and mask[8, 12] and not mask[4, 4]  # object plus 2 px
    assert not mask[obs.segmentation["cam"] == 9].any()  # robot pixels never masked
    out = res.masked.images["cam"]
    np.testing.assert_array_equal(out[~mask], obs.images["cam"][~mask])
    assert (out[10:16, 10:16, 0] < 200).all(), "the red object should be painted over"
    assert set(res.timings) == {"segment_ms", "inpaint_ms"}


def test_an_object_out_of_view_is_flagged_not_crashed():
    obs = toy_obs()
    masker = MASKERS.get("gt")(inpainter="ns")
    masker.reset(obs, "pick up the red cube", ("red cube",))
    obs.segmentation["cam"][obs.segmentation["cam"] == 5] = 0
    res = masker.mask(obs)
    assert not res.ok and not res.masks["cam"].any()
    np.testing.assert_array_equal(res.masked.images["cam"], obs.images["cam"])


def test_unknown_objects_and_inpainters_are_named():
    with pytest.raises(KeyError, match="did you mean 'telea'"):
        GTMaskerConfig(inpainter="tela")
    with pytest.raises(KeyError, match="blue cube"):
        GTMasker().reset(toy_obs(), "pick up the blue cube", ("blue cube",))


def test_dilation_zero_is_identity():
    m = np.zeros((5, 5), bool)
    m[2, 2] = True
    np.testing.assert_array_equal(dilate(m, 0), m)


@pytest.mark.sim
def test_gt_masker_removes_the_cube_on_a_real_frame(pick_cube_sim):
    obs = pick_cube_sim.reset(seed=0)
    masker = GTMasker()
    masker.reset(obs, pick_cube_sim.instruction, pick_cube_sim.task_objects)
    res = masker.mask(obs)
    cube = np.isin(obs.segmentation["base_camera"], obs.object_ids["red cube"])
    assert res.ok and res.masks["base_camera"][cube].all()
    img, out = obs.images["base_camera"].astype(int), res.masked.images["base_camera"].astype(int)
    redness = lambda im: (im[..., 0] - im[..., 1:].mean(-1))[cube].mean()  # noqa: E731
    assert redness(out) < 0.5 * redness(img)
