"""`pcd serve`: an in-house policy behind openpi's policy-server protocol.

On connect the server sends its metadata; then each binary message is one observation dict and gets
one response dict. Observations use openpi's key names:

    {"observation/image": uint8 [H, W, 3], "observation/state": float [P], "prompt": str}
    -> {"actions": float32 [H, D] (one chunk; AR: [1, D]), "server_timing": {"infer_ms": ...}}

so openpi clients (and a robot runtime written for π0) work unchanged. PCD needs more than one
chunk per image, so the metadata advertises ``pcd_protocol`` and these optional keys:

    "pcd/batch": True          "observation/image" is [B, H, W, 3] and "observation/state" [B, P]
    "pcd/num_samples": n, "pcd/seed": s   (sample families) -> "actions" [B, n, H, D], paired noises
    "pcd/prefix": int [B, d]   (token family) -> "logits" float64 [B, bins]: next-token logits

What the server refuses (a request that fails gets one line of error text as a text frame, the
connection is closed, as openpi's server does, and the traceback goes to the server's log, never to
the client):
- images of another size than the checkpoint's input (metadata ``image_shape``), unless the request
  asks for resizing with ``"pcd/resize": true`` (area interpolation, OpenCV);
- state of another size than the checkpoint's (``state_dim``), or with NaN or inf in it;
- batches over ``max_batch`` images: a request's cost is bounded, and since each connection has one
  request in flight and requests run first come, first served, a light client waits at most one bounded
  request per heavy client (``RemotePolicy`` splits bigger batches itself).

``GET /healthz`` answers 200.
"""

from __future__ import annotations

import asyncio
import logging
import time
import traceback
from concurrent.futures import ThreadPoolExecutor
from http import HTTPStatus

import numpy as np

from workers.policies.base import is_token_policy
from workers.remote import DEFAULT_MAX_MESSAGE_BYTES, wire
from workers.simulators.base import Observation

log = logging.getLogger(__name__)
PROTOCOL_VERSION = 1
DEFAULT_MAX_BATCH = 8  # images per request: benchmarks/policy_server_fairness.py (BENCHMARKS.md)


class PolicyServer:
    def __init__(self, policy, host: str = "127.0.0.1", port: int = 8000,
                 max_message_bytes: int = DEFAULT_MAX_MESSAGE_BYTES, camera: str | None = None,
                 max_batch: int = DEFAULT_MAX_BATCH):
        self.policy, self.host, self.port = policy, host, port
        cfg = getattr(policy, "cfg", None)
        # the view the policy reads (its checkpoint's main camera: 3rd_view_camera for a Bridge policy)
        camera = camera or (tuple(getattr(cfg, "cameras", ()) or ("base_camera",))[0])
        self.max_message_bytes, self.camera, self.max_batch = max_message_bytes, camera, max_batch
        size = getattr(cfg, "image_size", None)
        self.image_shape = None if size is None else (int(size), int(size), 3)  # None: any size (the control)
        state = getattr(cfg, "proprio_dim", None)
        self.state_dim = None if state is None else int(state)
        self._executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="policy-infer")
        self._calls = 0

    def metadata(self) -> dict:
        p = self.policy
        meta = {"server": "pcd-orchestrator", "pcd_protocol": PROTOCOL_VERSION, "family": p.family,
                "camera": self.camera, "max_batch": self.max_batch,
                "image_shape": None if self.image_shape is None else list(self.image_shape),
                "state_dim": self.state_dim, "resize": "only on request ('pcd/resize': true)"}
        if is_token_policy(p):
            meta.update(num_dims=int(p.num_dims), num_bins=int(p.num_bins))
        else:
            meta.update(horizon=int(p.cfg.horizon), action_dim=int(p.cfg.action_dim))
        return meta

    # -- one request -------------------------------------------------------------------------------
    def infer(self, request: dict) -> dict:
        t0 = time.perf_counter()
        if not isinstance(request, dict):
            raise ValueError(f"an observation must be a map, got {type(request).__name__}")
        obs_batch, batched = self._observations(request)
        instruction = request.get("prompt", "")
        if not isinstance(instruction, str):
            raise ValueError("'prompt' must be a string")
        out: dict = {}
        if is_token_policy(self.policy):
            if "pcd/prefix" in request:
                prefix = np.array(request["pcd/prefix"], dtype=np.int64).reshape(len(obs_batch), -1)
                out["logits"] = self.policy.session(obs_batch, instruction)(prefix)
            else:
                probs = self.policy.action_distribution(obs_batch, instruction)
                actions = self.policy.tokens_to_action(probs.argmax(-1))[:, None]  # [B, 1, D]: a chunk of 1
                out["actions"] = actions if batched else actions[0]
        else:
            n = int(request.get("pcd/num_samples", 1))
            if not 1 <= n <= 4096:
                raise ValueError(f"pcd/num_samples must be in [1, 4096], got {n}")
            self._calls += 1
            seed = int(request.get("pcd/seed", self._calls))
            x = self.policy.sample_actions(obs_batch, instruction, n, seed).astype(np.float32)
            out["actions"] = x if batched else (x[0, 0] if "pcd/num_samples" not in request else x[0])
        out["server_timing"] = {"infer_ms": 1e3 * (time.perf_counter() - t0)}
        return out

    def _observations(self, request: dict) -> tuple[list[Observation], bool]:
        image, state = request.get("observation/image"), request.get("observation/state")
        if not isinstance(image, np.ndarray) or image.dtype != np.uint8:
            raise ValueError("'observation/image' must be a uint8 array [H, W, 3] ([B, H, W, 3] with pcd/batch)")
        batched = bool(request.get("pcd/batch", False))
        images = image if batched else image[None]
        if images.ndim != 4 or images.shape[-1] != 3:
            raise ValueError(f"'observation/image' has shape {list(image.shape)}; expected [H, W, 3] or [B, H, W, 3]")
        if len(images) > self.max_batch:
            raise ValueError(f"a batch of {len(images)} images; this server takes at most {self.max_batch} per "
                             "request (metadata max_batch): split it")
        images = self._sized(images, bool(request.get("pcd/resize", False)))
        states = np.zeros((len(images), self.state_dim or 0), np.float32) if state is None else \
            np.asarray(state, np.float32)
        states = states if batched else states[None]
        if states.ndim != 2 or len(states) != len(images):
            raise ValueError(f"{len(images)} images but state of shape {list(states.shape)}")
        if self.state_dim is not None and states.shape[1] != self.state_dim:
            raise ValueError(f"state has {states.shape[1]} values; this policy takes {self.state_dim} "
                             "(metadata state_dim)")
        if not np.isfinite(states).all():
            raise ValueError("'observation/state' holds NaN or inf")
        step = int(request.get("pcd/step", 0))
        return [Observation(images={self.camera: np.ascontiguousarray(im)}, proprio=s, step=step)
                for im, s in zip(images, states, strict=True)], batched

    def _sized(self, images: np.ndarray, resize: bool) -> np.ndarray:
        """The images at the checkpoint's input size: as sent, or resized where the request asked."""
        if self.image_shape is None or images.shape[1:] == self.image_shape:
            return images
        h, w = self.image_shape[:2]
        if not resize:
            raise ValueError(f"images are {images.shape[1]}x{images.shape[2]}; this policy takes {h}x{w} "
                             "(metadata image_shape): send that size, or ask for resizing with 'pcd/resize': true")
        if min(images.shape[1:3]) < 1:
            raise ValueError(f"cannot resize an image of {images.shape[1]}x{images.shape[2]}")
        import cv2

        return np.stack([cv2.resize(im, (w, h), interpolation=cv2.INTER_AREA) for im in images])

    # -- transport ---------------------------------------------------------------------------------
    async def _handler(self, ws) -> None:
        import websockets

        await ws.send(wire.packb(self.metadata()))
        loop = asyncio.get_running_loop()
        while True:
            try:
                message = await ws.recv()
            except websockets.ConnectionClosed:
                return
            try:
                if isinstance(message, str):
                    raise ValueError("expected a binary msgpack message, got text")
                response = await loop.run_in_executor(self._executor, self.infer, wire.unpackb(message))
                await ws.send(wire.packb(response))
            except websockets.ConnectionClosed:
                return
            except Exception as err:  # noqa: BLE001 - one line to the client, the traceback to our log
                log.error("request from %s failed:\n%s", ws.remote_address, traceback.format_exc())
                line = f"{type(err).__name__}: {err}".splitlines()[0][:500]
                await ws.send(line)
                await ws.close(code=1011, reason="request failed")
                return

    @staticmethod
    def _health(connection, request):
        if request.path == "/healthz":
            return connection.respond(HTTPStatus.OK, "OK\n")
        return None

    async def serve(self, ready: asyncio.Event | None = None, stop: asyncio.Event | None = None) -> None:
        from websockets.asyncio.server import serve

        async with serve(self._handler, self.host, self.port, compression=None, max_size=self.max_message_bytes,
                         process_request=self._health) as server:
            self.port = server.sockets[0].getsockname()[1]  # the real port when 0 was asked for
            log.info("serving %s on ws://%s:%d", self.policy.family, self.host, self.port)
            if ready is not None:
                ready.set()
            await (stop.wait() if stop is not None else asyncio.Future())

    def run(self) -> None:
        asyncio.run(self.serve())


def serve_in_thread(server: PolicyServer):
    """Start ``server`` in a daemon thread (tests, benchmarks); returns a function that stops it."""
    import threading

    loop = asyncio.new_event_loop()
    ready, holder = threading.Event(), {}

    def main():
        async def go():
            holder["stop"] = asyncio.Event()
            started = asyncio.Event()
            task = asyncio.create_task(server.serve(started, holder["stop"]))
            await started.wait()
            ready.set()
            await task

        loop.run_until_complete(go())

    thread = threading.Thread(target=main, daemon=True, name="policy-server")
    thread.start()
    if not ready.wait(30):
        raise RuntimeError("policy server did not start within 30 s")

    def stop():
        loop.call_soon_threadsafe(holder["stop"].set)
        thread.join(10)

    return stop
