"""The LeRobot family in this project's venv: a LeRobot checkpoint is served from the LeRobot venv by a child
process (``workers.policies.lerobot.serve``), and driven through ``RemotePolicy`` like any served policy.

    policy = load_lerobot("checkpoints/lerobot_dp_put_on_plate_50")   # starts the server, connects
    x = policy.sample_actions([obs, masked], instruction, n=24, seed=7)
    policy.close()                                                      # stops it (also at exit)

The LeRobot venv's interpreter is ``$PCD_LEROBOT_PYTHON`` if set, else ``.venv-lerobot/bin/python`` at the
checkout's root (scripts/setup.sh makes it). The child finds this project's code on ``PYTHONPATH``.
"""

from __future__ import annotations

import atexit
import os
import subprocess
import sys
import threading
from collections import deque
from pathlib import Path

from workers.policies.lerobot import READY
from workers.remote.client import RemotePolicy

ROOT = Path(__file__).resolve().parents[3]
START_TIMEOUT_S = 300.0  # loading lerobot and a checkpoint takes 10-30 s here; a busy machine more


class LeRobotUnavailable(RuntimeError):
    """The LeRobot venv is missing, or its server did not start."""


def lerobot_python() -> str:
    """The LeRobot venv's interpreter, or LeRobotUnavailable saying how to get one."""
    path = os.environ.get("PCD_LEROBOT_PYTHON") or str(ROOT / ".venv-lerobot" / "bin" / "python")
    if not Path(path).is_file():
        raise LeRobotUnavailable(f"no LeRobot venv at {path}: run scripts/setup.sh (it makes .venv-lerobot from "
                                 "requirements/lerobot.txt), or point PCD_LEROBOT_PYTHON at a Python with lerobot "
                                 "0.4.4, websockets and msgpack")
    return path


def lerobot_command(module: str, *args: str, threads: int = 1) -> tuple[list[str], dict]:
    """(argv, environment) that run ``python -m module args`` in the LeRobot venv, with this project importable."""
    path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p)
    env = {**os.environ, "PYTHONPATH": path, "OMP_NUM_THREADS": str(threads)}
    return [lerobot_python(), "-m", module, *args], env


def serve_command(checkpoint: str, host: str = "127.0.0.1", port: int = 0, threads: int = 1,
                  extra: tuple[str, ...] = ()) -> tuple[list[str], dict]:
    """(argv, environment) that serve ``checkpoint`` from the LeRobot venv."""
    return lerobot_command("workers.policies.lerobot.serve", str(checkpoint), "--host", host, "--port", str(port),
                           "--threads", str(threads), *extra, threads=threads)


class LeRobotRemotePolicy(RemotePolicy):
    """A RemotePolicy to a LeRobot server this process started; ``close()`` stops the server."""

    def __init__(self, uri: str, process: subprocess.Popen, **kwargs):
        self.process = process
        super().__init__(uri, resize=True, **kwargs)  # frames go at the simulator's size; the server resizes them
        self.family = "lerobot"

    def stop(self) -> None:
        self.close()
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(10)
            except subprocess.TimeoutExpired:
                self.process.kill()


def load_lerobot(checkpoint: str, threads: int = 1) -> LeRobotRemotePolicy:
    """Start a LeRobot server for ``checkpoint`` on a free local port and connect to it."""
    argv, env = serve_command(checkpoint, threads=threads, extra=("--exit-with", str(os.getpid())))
    process = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    log: deque[str] = deque(maxlen=40)  # the server's last log lines, for an error that says why
    threading.Thread(target=lambda: log.extend(process.stderr), daemon=True).start()
    line = _ready_line(process, START_TIMEOUT_S, log)
    if line is None:
        process.kill()
        tail = "".join(log).strip().splitlines()[-8:]
        raise LeRobotUnavailable(f"the LeRobot server for {checkpoint} did not start (exit {process.wait()}):\n"
                                 + "\n".join(tail))
    threading.Thread(target=lambda: [None for _ in process.stdout], daemon=True).start()  # keep the pipe drained
    policy = LeRobotRemotePolicy(line.split()[-1], process)
    atexit.register(policy.stop)
    return policy


def _ready_line(process: subprocess.Popen, timeout_s: float, log: deque) -> str | None:
    """The server's "listening on ws://..." line (lerobot prints lines of its own before it), None if it exits or
    says nothing of the kind within ``timeout_s``."""
    box: list[str] = []

    def read() -> None:
        for line in process.stdout:
            if line.startswith(READY):
                box.append(line.strip())
                return
            log.append(line)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    reader.join(timeout_s)
    if not box and reader.is_alive():
        log.append(f"(no answer within {timeout_s:.0f} s)\n")
    return box[0] if box else None


def exec_in_lerobot(argv: list[str], env: dict) -> None:
    """Become ``argv`` (a LeRobot-venv command: ``pcd serve`` for a LeRobot checkpoint, ``pcd export-lerobot``)."""
    sys.stdout.flush()
    os.execve(argv[0], argv, env)
