import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from workers.runtime import render_env  # noqa: E402

os.environ.update(render_env())  # subprocesses (pcd CLI, Ray workers) inherit a working render setup
os.environ.setdefault("RAY_AUTH_MODE", "disabled")
os.environ.setdefault("WANDB_MODE", "disabled")

CHECKPOINT = ROOT / "checkpoints" / "ar_pick_cube"


@pytest.fixture(scope="session")
def ray_local():
    import ray

    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False,
             resources={"simulator": 2, "policy": 1, "masker": 1}, _node_ip_address="127.0.0.1")
    yield ray
    ray.shutdown()


@pytest.fixture(scope="session")
def pick_cube_sim():
    import torch

    torch.set_num_threads(1)
    from workers.simulators.maniskill import ManiSkillSimulator

    sim = ManiSkillSimulator("pick_cube")
    yield sim
    sim.close()
