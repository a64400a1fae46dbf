"""`record` writes the documented format, resumes, and skips nothing it already has."""

import json

import numpy as np
import pytest

from workers.simulators.recorder import RecordConfig, episode_path, record

pytestmark = pytest.mark.sim


def test_record_writes_the_documented_format_and_resumes(tmp_path):
    cfg = RecordConfig(task="put_on_plate", out_dir=str(tmp_path), episodes=1, shift="dim")
    assert record(cfg) == (1, 0)
    with np.load(episode_path(tmp_path, 0)) as d:
        t = len(d["actions"])
        assert d["images"].shape == (t, 128, 128, 3) and d["images"].dtype == np.uint8
        assert d["masks"].shape == (t, 2, 128, 128) and d["masks"][0].reshape(2, -1).any(axis=1).all()
        assert list(d["mask_names"]) == ["red cube", "white plate"]
        assert d["proprio"].shape == (t, 5) and d["actions"].shape == (t, 7)
        assert str(d["task"]) == "put_on_plate" and str(d["shift"]) == "dim"
        assert json.loads(str(d["scene"]))["brightness"] == pytest.approx(0.35)
    assert record(cfg) == (0, 0)  # resumed: nothing left to record
