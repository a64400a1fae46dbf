"""Grounding DINO's code path on a tiny randomly initialised model the test builds and saves
(random weights: boxes are meaningless; loading, prompting, thresholds and mapping are exercised)."""

import numpy as np
import pytest
import torch

from workers.maskers import Track2Mask, Track2MaskConfig
from workers.maskers.grounding_dino import GroundingDinoDetector
from workers.simulators.base import Observation

WORDS = ["[PAD]", "[UNK]", "[CLS]", "[SEP]", "[MASK]", ".", "red", "cube", "white", "plate"]


@pytest.fixture(scope="module")
def tiny_gdino(tmp_path_factory):
    return build_tiny_gdino(tmp_path_factory.mktemp("gdino"))


def build_tiny_gdino(out):
    from transformers import (
        BertConfig,
        BertTokenizerFast,
        GroundingDinoConfig,
        GroundingDinoForObjectDetection,
        GroundingDinoImageProcessor,
        GroundingDinoProcessor,
        SwinConfig,
    )

    (out / "vocab.txt").write_text("\n".join(WORDS) + "\n")
    cfg = GroundingDinoConfig(
        backbone_config=SwinConfig(embed_dim=16, depths=[1, 1, 1, 1], num_heads=[1, 1, 1, 1], window_size=4,
                                   out_indices=[2, 3, 4], image_size=256),
        text_config=BertConfig(vocab_size=len(WORDS), hidden_size=32, num_hidden_layers=1, num_attention_heads=2,
                               intermediate_size=64),
        d_model=32, encoder_layers=1, decoder_layers=2, encoder_attention_heads=2, decoder_attention_heads=2,
        encoder_ffn_dim=64, decoder_ffn_dim=64, num_queries=8, encoder_n_points=2, decoder_n_points=2,
        max_text_len=32)
    torch.manual_seed(0)
    GroundingDinoForObjectDetection(cfg).save_pretrained(out)
    GroundingDinoProcessor(image_processor=GroundingDinoImageProcessor(size={"shortest_edge": 256,
                                                                             "longest_edge": 256}),
                           tokenizer=BertTokenizerFast(vocab_file=str(out / "vocab.txt"))).save_pretrained(out)
    return out


def test_detector_loads_locally_and_maps_boxes_to_nouns(tiny_gdino):
    det = GroundingDinoDetector(str(tiny_gdino), box_threshold=0.0, text_threshold=0.0)
    image = np.random.default_rng(0).integers(0, 255, (128, 128, 3), dtype=np.uint8)
    boxes = det.detect(image, ["red cube", "white plate"])
    assert set(boxes) == {"red cube", "white plate"}
    found = [b for b in boxes.values() if b is not None]
    assert found and all(0 <= x0 <= x1 < 128 and 0 <= y0 <= y1 < 128 for x0, y0, x1, y1 in found)
    strict = GroundingDinoDetector(str(tiny_gdino), box_threshold=1.01, text_threshold=1.01)
    assert strict.detect(image, ["red cube"]) == {"red cube": None}  # nothing clears the thresholds


def test_nothing_found_on_frame_zero_is_a_flagged_episode(tiny_gdino):
    img = np.full((64, 64, 3), 90, np.uint8)
    obs = Observation(images={"cam": img}, proprio=np.zeros(5, np.float32), step=0)
    masker = Track2Mask(Track2MaskConfig(annotator="grounding_dino", tracker="opencv", annotator_options={
        "grounding_dino_path": str(tiny_gdino), "box_threshold": 1.01}))
    masker.reset(obs, "pick up the red cube", ("red cube",))
    assert masker.missing == ("red cube",) and not masker.mask(obs).ok


def test_a_missing_model_directory_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="grounding_dino_path"):
        GroundingDinoDetector(str(tmp_path))
