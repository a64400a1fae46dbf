"""`ray job submit` of a sweep against a local head on loopback (the README's cluster recipe)."""

import json
import os
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import pytest

from tests.conftest import CHECKPOINT, ROOT

pytestmark = [pytest.mark.e2e, pytest.mark.sim, pytest.mark.ray, pytest.mark.first]
RAY = str(Path(sys.executable).parent / "ray")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_sweep_runs_as_a_ray_job(tmp_path):
    gcs, dash, agent_http, agent_grpc, metrics, runtime_env = (free_port() for _ in range(6))
    temp_dir = tempfile.mkdtemp(prefix="pcdray", dir="/tmp")  # short: Ray's unix socket paths have a length cap
    env = {**os.environ, "RAY_AUTH_MODE": "disabled"}
    head = subprocess.Popen(
        [RAY, "start", "--head", "--block", f"--port={gcs}", "--node-ip-address=127.0.0.1",
         "--dashboard-host=127.0.0.1", f"--dashboard-port={dash}", "--num-cpus=2", "--disable-usage-stats",
         # own ports for every agent: another Ray (the test session's) must not collide with this head's
         f"--dashboard-agent-listen-port={agent_http}", f"--dashboard-agent-grpc-port={agent_grpc}",
         f"--metrics-export-port={metrics}", f"--runtime-env-agent-port={runtime_env}",
         f"--temp-dir={temp_dir}", "--resources", json.dumps({"simulator": 1, "policy": 1, "masker": 1})],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        cfg, store = tmp_path / "job.yaml", tmp_path / "job.sqlite"
        cfg.write_text(textwrap.dedent(f"""
            name: job
            store: {store}
            tasks: [pick_cube]
            policies: {{ar_pick_cube: {CHECKPOINT}}}
            grid: {{method: [base, pcd], alpha: [1.0]}}
            episodes: 1
            max_steps: 10
        """))
        submit = [RAY, "job", "submit", "--address", f"http://127.0.0.1:{dash}", "--working-dir", str(ROOT),
                  "--runtime-env-json", json.dumps({"excludes": [".venv", ".cache", "runs", ".git"],
                                                    "env_vars": {"PCD_CODE_VERSION": "job-test-version"}}),
                  "--", "python", "-m", "orchestrator.cli", "sweep", str(cfg), "--no-wandb"]
        deadline = time.time() + 150
        not_ready = ("Connection", "try again later")  # the job API and its agent come up after the head
        while True:
            res = subprocess.run(submit, env=env, capture_output=True, text=True, timeout=600)
            if res.returncode == 0 or time.time() > deadline or not any(
                    m in res.stderr + res.stdout for m in not_ready):
                break
            time.sleep(3)
        assert res.returncode == 0, (res.stdout + res.stderr)[-3000:]
        assert "succeeded" in res.stdout and "2 to run" in res.stdout
        rows = sqlite3.connect(store).execute("SELECT status, provenance FROM trials").fetchall()
        assert [r[0] for r in rows] == ["ok", "ok"]
        # the upload has no .git: the code version is the one the submitter passed
        assert all(json.loads(r[1])["code"] == {"commit": "job-test-version", "dirty": None} for r in rows)
    finally:
        os.killpg(head.pid, signal.SIGTERM)
        head.wait(timeout=60)
        shutil.rmtree(temp_dir, ignore_errors=True)
