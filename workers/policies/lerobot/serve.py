"""Serve a LeRobot checkpoint with the policy-server protocol, from the LeRobot venv:

    .venv-lerobot/bin/python -m workers.policies.lerobot.serve CHECKPOINT [--host H] [--port P] [--threads N]

``pcd serve CHECKPOINT`` runs this for a LeRobot checkpoint, and ``workers.policies.lerobot.host`` for a sweep's
replica. With ``--port 0`` it picks a free port. Its first line of standard output, once it listens, is
``listening on ws://HOST:PORT``; the rest goes to the log (standard error).
"""

from __future__ import annotations

import argparse
import asyncio
import logging
import sys

import torch

from workers.policies.lerobot import READY, exit_with
from workers.policies.lerobot.policy import LeRobotPolicy
from workers.remote.server import PolicyServer


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m workers.policies.lerobot.serve",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("checkpoint", help="a LeRobot pretrained_model folder (config.json, model.safetensors, ...)")
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=8000)
    parser.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    parser.add_argument("--camera", default=None,
                        help="the simulator view it reads (default: its image feature's name: "
                             "observation.images.<camera>)")
    parser.add_argument("--allow-origin", action="append", default=[], help="a browser origin that may connect")
    parser.add_argument("--exit-with", type=int, default=None, metavar="PID",
                        help="exit when the process PID (the one that started this server) is gone")
    args = parser.parse_args(argv)
    if args.exit_with is not None:
        exit_with(args.exit_with)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s", stream=sys.stderr)
    torch.set_num_threads(max(1, args.threads))
    server = PolicyServer(LeRobotPolicy.from_checkpoint(args.checkpoint, camera=args.camera), args.host, args.port,
                          allowed_origins=tuple(args.allow_origin))

    async def run() -> None:
        ready = asyncio.Event()
        task = asyncio.create_task(server.serve(ready))
        await ready.wait()
        print(f"{READY} ws://{args.host}:{server.port}", flush=True)
        await task

    try:
        asyncio.run(run())
    except KeyboardInterrupt:
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
