"""Grounding DINO through transformers, from a user's local directory (never the hub).

The directory is what ``save_pretrained`` writes for the model and its processor (for instance a
copy of IDEA-Research/grounding-dino-tiny fetched on a machine with network). Thresholds follow
the reference: box 0.25, text 0.3. Each noun becomes one phrase of the prompt ("red cube. plate.");
a detection is assigned to the noun its phrase matches best, and each noun keeps its best box.
"""

from __future__ import annotations

import difflib
from pathlib import Path

import numpy as np


class GroundingDinoDetector:
    def __init__(self, path: str, box_threshold: float = 0.25, text_threshold: float = 0.3, threads: int = 1):
        import torch  # lazy: torch (seconds to import) only where tensors are made

        # lazy: transformers only where its models are built
        from transformers import AutoModelForZeroShotObjectDetection, AutoProcessor

        if not path or not (Path(path) / "config.json").is_file():
            raise FileNotFoundError(f"Grounding DINO needs a local model directory with config.json "
                                    f"(annotator option grounding_dino_path); got {path!r}")
        torch.set_num_threads(threads)
        self.processor = AutoProcessor.from_pretrained(path, local_files_only=True)
        self.model = AutoModelForZeroShotObjectDetection.from_pretrained(path, local_files_only=True).eval()
        self.box_threshold, self.text_threshold = box_threshold, text_threshold

    def detect(self, image: np.ndarray, nouns: list[str]) -> dict[str, tuple[int, int, int, int] | None]:
        import torch  # lazy: torch (seconds to import) only where tensors are made

        prompt = " ".join(f"{n.lower()}." for n in nouns)
        inputs = self.processor(images=image, text=prompt, return_tensors="pt")
        with torch.inference_mode():
            outputs = self.model(**inputs)
        h, w = image.shape[:2]
        result = self.processor.post_process_grounded_object_detection(
            outputs, inputs["input_ids"], threshold=self.box_threshold, text_threshold=self.text_threshold,
            target_sizes=[(h, w)])[0]
        best: dict[str, tuple[float, tuple[int, int, int, int]]] = {}
        labels = result.get("text_labels", result.get("labels", []))
        for score, label, box in zip(result["scores"].tolist(), labels, result["boxes"].tolist(), strict=True):
            match = difflib.get_close_matches(str(label), nouns, n=1, cutoff=0.0)
            if not match:
                continue
            x0, y0, x1, y1 = (int(round(v)) for v in box)
            box_px = (max(0, x0), max(0, y0), min(w - 1, x1), min(h - 1, y1))
            if score > best.get(match[0], (-1.0, None))[0]:
                best[match[0]] = (score, box_px)
        return {n: best[n][1] if n in best else None for n in nouns}
