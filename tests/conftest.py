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
# nothing in the tests downloads models: the LeRobot venv's transformers and huggingface_hub never reach for the
# network (CI has none but the package registry)
os.environ.setdefault("HF_HUB_OFFLINE", "1")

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


def pytest_collection_modifyitems(items):
    """The longest tests first (marked ``first``: minutes each), then the rest of the files with end-to-end tests,
    each file's tests together (module fixtures are built once), then the unit tests. Under pytest-xdist's
    work stealing (`make test`: two workers) the long ones then start at once, and the workers finish together
    instead of one running the last long test alone."""
    heavy = {item.module.__name__ for item in items if item.get_closest_marker("e2e")}
    items.sort(key=lambda item: (item.get_closest_marker("first") is None, item.module.__name__ not in heavy))
