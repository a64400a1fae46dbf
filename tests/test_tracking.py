"""wandb offline: what a sweep logs can be read back from the run's own log file."""

import collections
import json

from orchestrator.report.cells import summarise
from orchestrator.spec import TrialSpec
from orchestrator.tracking import Tracker, read_offline_records, resolve_mode, wait_for_offline_log


def spec(seed, method="pcd"):
    return TrialSpec(task="pick_cube", policy="p", policy_sha="x", method=method, alpha=1.0 if method == "pcd" else 0.0,
                     annotator="gt" if method == "pcd" else None, tracker="gt" if method == "pcd" else None,
                     inpainter="telea" if method == "pcd" else None, beta=0.0,
                     strategy="all" if method == "pcd" else None,
                     decoder_preset="default", shift="train", episode=seed, seed=seed, family="ar",
                     cfg_weight=0.0, cfg_start=0, num_samples=0)


def result(success):
    return {"success_any": success, "success_final": success, "first_success_step": 20 if success else None,
            "steps": 50, "mask_failures": 0, "timings_ms": {"policy_ms": 4.0}, "changed_dims": 3}


def test_offline_run_logs_trials_table_and_summaries(tmp_path, monkeypatch):
    monkeypatch.delenv("WANDB_MODE", raising=False)
    trials = [(spec(0), result(True)), (spec(1), result(False)), (spec(0, "base"), result(True))]
    tracker = Tracker("offline", "pcd-test", "tiny", {"episodes": 2}, tmp_path)
    for s, r in trials:
        tracker.trial(s, r)
    tracker.finish(summarise(trials))

    [wandb_file] = list(tmp_path.glob("wandb/offline-run-*/run-*.wandb"))
    assert wait_for_offline_log(wandb_file, 0.0)  # finish() returned once the log ended in its exit record
    assert not wait_for_offline_log(tmp_path / "no-such-run.wandb", 0.3)
    records = read_offline_records(wandb_file)
    history = [{"/".join(i.nested_key) or i.key: json.loads(i.value_json) for i in r.history.item}
               for r in records if r.WhichOneof("record_type") == "history"]
    kinds = collections.Counter(r.WhichOneof("record_type") for r in records)  # named if this ever fails
    assert [h["trials_done"] for h in history if "trials_done" in h] == [1, 2, 3], (wandb_file, kinds, history)
    summary = {}
    for r in records:
        if r.WhichOneof("record_type") == "summary":
            for u in r.summary.update:
                summary[u.key or "/".join(u.nested_key)] = json.loads(u.value_json)
    assert summary["pick_cube/train/p/pcd/a1/gt/gt/telea/b0/all/success_any"] == 0.5
    assert summary["pick_cube/train/p/base/success_final"] == 1.0
    [table] = list(tmp_path.glob("wandb/offline-run-*/files/media/table/trials_*.table.json"))
    data = json.loads(table.read_text())
    assert data["columns"][:7] == ["trial_id", "task", "shift", "max_steps", "chunk_execution", "policy", "method"]
    assert len(data["data"]) == 3


def test_mode_resolution(monkeypatch, tmp_path):
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.delenv("WANDB_MODE", raising=False)
    monkeypatch.delenv("WANDB_API_KEY", raising=False)
    assert resolve_mode("auto") == "offline"
    monkeypatch.setenv("WANDB_API_KEY", "k")
    assert resolve_mode("auto") == "online"
    monkeypatch.setenv("WANDB_MODE", "disabled")
    assert resolve_mode("auto") == "off" and resolve_mode("offline") == "offline"
    assert Tracker("off", "p", "n", {}, tmp_path).run is None
