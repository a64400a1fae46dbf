"""A LeRobot ``pretrained_model`` folder with its float32 weights stored as float16, for committing checkpoints
(16.1 M parameters: 64 MB -> 32 MB). lerobot's ``from_pretrained`` loads them into its float32 modules (a cast
on load); everything else in the folder is copied as it is.

    python -m workers.policies.lerobot.half SRC DST
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np
from safetensors.numpy import load_file, save_file

WEIGHTS = "model.safetensors"


def half_copy(src: str | Path, dst: str | Path) -> Path:
    src, dst = Path(src), Path(dst)
    if dst.exists():
        raise FileExistsError(f"{dst} exists")
    tmp = dst.with_name(dst.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    shutil.copytree(src, tmp)  # train_config.json too: the recipe it was trained with
    weights = load_file(str(src / WEIGHTS))
    save_file({k: v.astype(np.float16) if v.dtype == np.float32 else v for k, v in weights.items()}, str(tmp / WEIGHTS))
    tmp.rename(dst)  # whole or absent
    return dst


if __name__ == "__main__":
    print(half_copy(sys.argv[1], sys.argv[2]))
