"""Where the policy looks: a gradient attribution of the chosen action with respect to the image.

For each action dimension d, the gradient of the policy's score for its action (token policies: the
log-probability of the chosen token, teacher-forced; diffusion and flow policies: the denoised first
action from the step's seeded noise) with respect to the input pixels; |gradient| summed over colour
channels, lightly blurred, normalised to sum 1, then averaged over the D dimensions (as the paper's
class-activation maps are averaged over the 7 action dimensions). Vanilla gradients rather than
Grad-CAM: they need no choice of layer, so one rule covers the CNN families and the π0 ViT alike.

    sal = saliency(policy, obs, instruction, action=executed_action, seed=step_seed)   # [H, W], sums to 1
    share = mass_inside(sal, task_object_mask)

A policy only needs ``action_scores(images_float, obs_batch, instruction, action, seed) -> [B, D]``,
differentiable in the images (the in-house families implement it; a toy model can too).
"""

from __future__ import annotations

import numpy as np

from workers.simulators.base import Observation

BLUR_SIGMA = 1.0


def saliency(policy, obs, instruction: str, camera: str = "base_camera", action=None, seed: int = 0,
             blur_sigma: float = BLUR_SIGMA) -> np.ndarray:
    import cv2  # lazy: OpenCV only where images are resized or drawn
    import torch  # lazy: torch (seconds to import) only where tensors are made

    image = torch.tensor(obs.images[camera], dtype=torch.float32)[None].requires_grad_(True)
    scores = policy.action_scores(image, [obs], instruction, action=action, seed=seed)[0]
    maps = []
    for d in range(scores.shape[0]):
        (grad,) = torch.autograd.grad(scores[d], image, retain_graph=d + 1 < scores.shape[0])
        m = grad[0].abs().sum(-1).numpy().astype(np.float64)
        if blur_sigma > 0:
            m = cv2.GaussianBlur(m, (0, 0), blur_sigma)
        total = m.sum()
        if total > 0:
            maps.append(m / total)
    if not maps:
        return np.zeros(image.shape[1:3])
    return np.mean(maps, axis=0)


def mass_inside(sal: np.ndarray, mask: np.ndarray) -> float:
    """Share of the saliency mass inside ``mask`` (nan for an all-zero map)."""
    total = float(sal.sum())
    return float(sal[np.asarray(mask, bool)].sum() / total) if total > 0 else float("nan")


def episode_saliency(policy, frames: dict, instruction: str, seed: int, camera: str = "base_camera") -> dict:
    """Saliency of each executed action on the original (and, with a masker, the masked) frames of one
    saved episode (``frames``: a trial's npz as a dict), and each step's mass inside the ground-truth
    task-object mask. Returns {"maps": {"original": [T, H, W], ...}, "mass_in_objects": {...}}."""

    steps = len(frames[f"{camera}/original"])
    kinds = [k for k in ("original", "masked") if f"{camera}/{k}" in frames]
    maps = {k: np.zeros((steps, *frames[f"{camera}/original"].shape[1:3]), np.float32) for k in kinds}
    mass = {k: [] for k in kinds}
    gt = frames.get(f"{camera}/gt_mask")
    views = sorted({key.split("/")[0] for key in frames if key.endswith("/original")})
    for t in range(steps):
        for k in kinds:  # every saved view (multi-view policies), each as original or masked frame
            images = {v: frames.get(f"{v}/{k}", frames[f"{v}/original"])[t] for v in views}
            obs = Observation(images=images, proprio=frames["proprio"][t], step=t)
            m = saliency(policy, obs, instruction, camera, action=frames["action"][t], seed=seed * 100_003 + t)
            maps[k][t] = m
            if gt is not None:
                mass[k].append(mass_inside(m, gt[t]))
    return {"maps": maps, "mass_in_objects": {k: v for k, v in mass.items() if v}}
