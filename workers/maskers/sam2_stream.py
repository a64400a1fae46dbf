"""SAM2's video predictor, fed numpy frames one control step at a time.

SAM2's ``init_state`` wants a whole video (a JPEG folder or an mp4). A robot episode arrives frame
by frame, so this adapter builds the same inference state around a growing frame list, prompts
frame 0 with the annotation (box, points or mask), and asks ``propagate_in_video`` for exactly the
newest frame each step (SAM2's memory bank carries the track).

Weights: a user's local checkpoint (``checkpoint=``, SAM2's own format: a torch file with the
state dict under "model", loaded with weights_only=True by SAM2). Nothing is downloaded; the
``from_pretrained`` / hub paths are never used. ``allow_random_weights=True`` builds an untrained
model: for tests of the code path only (its masks are meaningless).
"""

from __future__ import annotations

import functools
import os
from collections import OrderedDict

import cv2
import numpy as np
import torch

from workers.maskers.annotators import Annotation

IMG_MEAN = np.array([0.485, 0.456, 0.406], dtype=np.float32)
IMG_STD = np.array([0.229, 0.224, 0.225], dtype=np.float32)


@functools.cache  # one model per process: a masker session per episode must not reload the weights
def build_video_predictor(config: str, checkpoint: str | None, image_size: int, allow_random_weights: bool):
    import sam2.sam2_video_predictor as video_module  # lazy: SAM2 and its torch, only where the SAM2 tracker runs
    from sam2.build_sam import build_sam2_video_predictor  # lazy: SAM2 and its torch, only where the SAM2 tracker runs

    video_module.tqdm = lambda iterable, **_: iterable  # its propagate loop draws a bar per call otherwise

    if checkpoint is None and not allow_random_weights:
        raise FileNotFoundError("tracker 'sam2' needs a local SAM2 checkpoint (tracker option checkpoint=...); "
                                "no weights are downloaded")
    if checkpoint is not None and not os.path.isfile(checkpoint):
        raise FileNotFoundError(f"SAM2 checkpoint {checkpoint} does not exist")
    overrides = [f"++model.image_size={image_size}"]
    predictor = build_sam2_video_predictor(config, ckpt_path=checkpoint, device="cpu",
                                           hydra_overrides_extra=overrides)
    predictor.fill_hole_area = 0  # the hole filling needs SAM2's CUDA extension
    return predictor


class SAM2StreamTracker:
    def __init__(self, checkpoint: str | None = None, config: str = "configs/sam2.1/sam2.1_hiera_t.yaml",
                 image_size: int = 512, allow_random_weights: bool = False):
        self.predictor = build_video_predictor(config, checkpoint, image_size, allow_random_weights)
        self.image_size = image_size

    def _prep(self, frame: np.ndarray) -> torch.Tensor:
        img = cv2.resize(frame, (self.image_size, self.image_size), interpolation=cv2.INTER_LINEAR)
        img = (img.astype(np.float32) / 255.0 - IMG_MEAN) / IMG_STD
        return torch.from_numpy(img).permute(2, 0, 1)

    def _new_state(self, frame: np.ndarray) -> dict:
        h, w = frame.shape[:2]
        cpu = torch.device("cpu")
        state = {"images": [self._prep(frame)], "num_frames": 1, "offload_video_to_cpu": False,
                 "offload_state_to_cpu": False, "video_height": h, "video_width": w, "device": cpu,
                 "storage_device": cpu, "point_inputs_per_obj": {}, "mask_inputs_per_obj": {},
                 "cached_features": {}, "constants": {}, "obj_id_to_idx": OrderedDict(),
                 "obj_idx_to_id": OrderedDict(), "obj_ids": [], "output_dict_per_obj": {},
                 "temp_output_dict_per_obj": {}, "frames_tracked_per_obj": {}}
        self.predictor._get_image_feature(state, frame_idx=0, batch_size=1)
        return state

    @torch.inference_mode()
    def reset(self, first_obs, camera: str, annotations: dict[str, Annotation]) -> None:
        self.camera, self.nouns = camera, list(annotations)
        self.state = self._new_state(first_obs.images[camera])
        for obj_id, noun in enumerate(self.nouns):
            ann = annotations[noun]
            if ann.mask is not None:
                self.predictor.add_new_mask(self.state, frame_idx=0, obj_id=obj_id, mask=ann.mask.astype(bool))
            else:
                pts = None if ann.points is None else np.asarray(ann.points, np.float32)
                labels = None if pts is None else np.ones(len(pts), np.int32)
                box = None if ann.box is None else np.asarray(ann.box, np.float32)
                self.predictor.add_new_points_or_box(self.state, frame_idx=0, obj_id=obj_id, points=pts,
                                                     labels=labels, box=box)
        self.t = 0

    @torch.inference_mode()
    def track(self, obs) -> dict[str, np.ndarray]:
        if self.t > 0:
            self.state["images"].append(self._prep(obs.images[self.camera]))
            self.state["num_frames"] += 1
        out = {}
        for frame_idx, obj_ids, logits in self.predictor.propagate_in_video(
                self.state, start_frame_idx=self.t, max_frame_num_to_track=0):
            assert frame_idx == self.t
            for obj_id, lg in zip(obj_ids, logits, strict=True):
                out[self.nouns[obj_id]] = (lg[0] > 0).cpu().numpy()
        self.state["images"][self.t] = None  # frames already tracked are never read again
        self.state["cached_features"] = {}
        self.t += 1
        return out
