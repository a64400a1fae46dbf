"""Weights & Biases tracking: one run per sweep, one row per finished trial, per-cell summaries.

Mode ``auto`` (the default) logs online when an API key is configured (WANDB_API_KEY or a wandb
login in ~/.netrc) and offline otherwise: the run lands under ``<store dir>/wandb/offline-run-*``
and ``wandb sync`` uploads it later. ``off`` (or ``pcd sweep --no-wandb``) logs nothing.
"""

from __future__ import annotations

import os
import struct
import time
from pathlib import Path

from orchestrator.axes import AXES, cell_axes
from orchestrator.methods import method
from orchestrator.spec import TrialSpec, decoder_knobs


def resolve_mode(mode: str) -> str:
    if mode != "auto":
        return mode
    if os.environ.get("WANDB_MODE") in ("offline", "disabled", "online"):
        return {"disabled": "off"}.get(os.environ["WANDB_MODE"], os.environ["WANDB_MODE"])
    netrc = Path.home() / ".netrc"
    has_key = bool(os.environ.get("WANDB_API_KEY")) or (netrc.is_file() and "api.wandb.ai" in netrc.read_text())
    return "online" if has_key else "offline"


class Tracker:
    """No-op when mode is ``off``; otherwise a wandb run named after the sweep."""

    def __init__(self, mode: str, project: str, sweep_name: str, config: dict, directory: Path):
        self.mode = resolve_mode(mode)
        self.run = None
        self.rows: list[list] = []
        if self.mode == "off":
            return
        import wandb  # lazy: optional (W&B), and seconds to import

        directory.mkdir(parents=True, exist_ok=True)
        self.run = wandb.init(
            project=project,
            name=sweep_name,
            group=sweep_name,
            config=config,
            mode=self.mode,
            dir=str(directory),
            reinit="create_new",
            settings=wandb.Settings(console="off", silent=True, x_disable_stats=True),
        )

    # who, where, every axis a table's cell groups by (orchestrator.axes), the seed, then what happened
    SCENE_COLUMNS = [a.name for a in AXES if a.scene]
    AXIS_COLUMNS = [*SCENE_COLUMNS, *(a.name for a in cell_axes())]
    RESULT_COLUMNS = ["success_any", "success_final", "first_success_step", "steps", "mask_failures", "pcd_fallback"]
    COLUMNS = ["trial_id", "task", *SCENE_COLUMNS, "policy", *(a.name for a in cell_axes()), "seed", *RESULT_COLUMNS,
               "decoder", "policy_ms"]

    def trial(self, spec: TrialSpec, result: dict) -> None:
        if self.run is None:
            return
        # a W&B table column holds one type: a tuple (pcd_steps) goes in as its text
        values = [str(v) if isinstance(v := getattr(spec, c), tuple) else v for c in self.AXIS_COLUMNS]
        scene, axes = values[:len(self.SCENE_COLUMNS)], values[len(self.SCENE_COLUMNS):]
        row = [spec.trial_id, spec.task, *scene, spec.policy_label, *axes, spec.seed,
               *(bool(result[c]) if c.startswith("success") else result.get(c) for c in self.RESULT_COLUMNS),
               decoder_knobs(spec), result["timings_ms"].get("policy_ms", 0.0)]
        self.rows.append(row)
        self.run.log({"trials_done": len(self.rows), "success_any": float(result["success_any"])})

    def finish(self, cells: list[dict]) -> None:
        """Per-cell summaries (``orchestrator.report.cells.summarise`` rows) into the run's summary."""
        if self.run is None:
            return
        import wandb  # lazy: optional (W&B), and seconds to import

        self.run.log({"trials": wandb.Table(columns=self.COLUMNS, data=self.rows)})
        for c in cells:
            key = f"{c['task']}/{c['shift']}/{c['policy_label']}/{c['method']}"
            if not method(c["method"]).baseline:
                key += method(c["method"]).run_key(c)
                key += f"/{c['annotator']}/{c['tracker']}/{c['inpainter']}/b{c['beta']:g}/{c['strategy']}"
                key += f"/{c['decoder'].replace(' ', '/')}" if c["decoder"] != "-" else ""
            self.run.summary[f"{key}/success_any"] = c["any_step"]["rate"]
            self.run.summary[f"{key}/success_final"] = c["final_step"]["rate"]
            self.run.summary[f"{key}/n"] = c["any_step"]["n"]
            if c["pcd_fallback"] is not None:
                self.run.summary[f"{key}/pcd_fallback"] = c["pcd_fallback"]
        log = Path(self.run.dir).parent / f"run-{self.run.id}.wandb"
        self.run.finish()
        self.run = None
        if self.mode == "offline":
            wait_for_offline_log(log)


def wait_for_offline_log(path: Path, timeout_s: float = 30.0) -> bool:
    """``run.finish()`` can return before wandb's service has written an offline run's log out (seen
    in clean-clone test runs: the file held no record yet, and every record moments later). Wait, at
    most ``timeout_s``, until the log ends with its exit record, so that a finished sweep's offline run
    is complete on disk for ``wandb sync`` or a copy. False if it never does (the run is left as wandb wrote it)."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            records = read_offline_records(path)
            if records and records[-1].WhichOneof("record_type") == "exit":
                return True
        except Exception:  # noqa: BLE001 - a log still being written may end in a partial record
            pass
        if time.monotonic() > deadline:
            return False
        time.sleep(0.2)


def read_offline_records(wandb_file: str | Path) -> list:
    """Parse an offline run's ``run-*.wandb`` file (a LevelDB-style log of protobuf Records).

    Used by the tests to read back what was logged, and handy to inspect a run before ``wandb sync``.
    Layout: a 7-byte header (":W&B", magic 0xBEE1, version), then 32 KiB blocks of chunks, each
    with a 7-byte header (crc32c, length, type: 1 full, 2 first, 3 middle, 4 last).
    """

    from wandb.proto import wandb_internal_pb2  # lazy: optional (W&B), and seconds to import

    data = Path(wandb_file).read_bytes()
    if data[:4] != b":W&B":
        raise ValueError(f"{wandb_file} is not a wandb run log")
    block, pos, pending, out = 32768, 7, b"", []
    while pos + 7 <= len(data):
        if block - pos % block < 7:  # the block's tail is zero padding
            pos += block - pos % block
            continue
        _, length, kind = struct.unpack("<IHB", data[pos : pos + 7])
        chunk = data[pos + 7 : pos + 7 + length]
        pos += 7 + length
        if kind in (1, 4):
            record = wandb_internal_pb2.Record()
            record.ParseFromString(pending + chunk if kind == 4 else chunk)
            out.append(record)
            pending = b""
        elif kind in (2, 3):
            pending += chunk
        elif kind == 0 and length == 0:
            pos += block - pos % block
    return out
