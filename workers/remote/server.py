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
    "pcd/history": uint8 [B, W-1, H, W, 3], "pcd/history_state": [B, W-1, P]   each row's earlier views, for a
                               policy that reads W observations (metadata ``observation_window``; a LeRobot
                               Diffusion Policy's n_obs_steps); without them its first view repeats

What the server refuses (a request that fails gets one line of error text as a text frame, the
connection is closed, as openpi's server does, and the traceback goes to the server's log, never to
the client):
- images of another size than the checkpoint's input (metadata ``image_shape``), unless the request
  asks for resizing with ``"pcd/resize": true`` (area interpolation, OpenCV);
- state of another size than the checkpoint's (``state_dim``), or with NaN or inf in it;
- batches over ``max_batch`` images, and more than ``max_samples`` samples per image (both in the
  metadata; ``RemotePolicy`` splits bigger batches itself);
- a batch of no images, and a ``pcd/prefix`` that is not integer tokens [B, d] of the policy's bins;
- a browser page's request (an ``Origin`` header) unless its origin is listed (``allowed_origins``,
  ``pcd serve --allow-origin``), and a ``Host`` that is not this server's name (workers/remote/hosts.py).
A request that fails on the server's side (not on its input) gets "the server failed on this request",
never the exception's own text.

**Scheduled by work, not by request.** A sample request is cut into jobs of at most ``work_quantum``
sampled actions (images x samples; one image at least), and every connection submits its next job only
when its last one is done, to one inference thread that takes jobs first come, first served: the
connections with work take turns job by job, so a light client waits for at most one job per heavy
client, however much that client asked for (``benchmarks/policy_server_fairness.py``). The jobs of one
request are images of it, with the same seed, so their samples are those of one call up to float rounding
of the batch size.

``GET /healthz`` answers 200.
"""

from __future__ import annotations

import asyncio
import logging
import threading
import time
import traceback
from concurrent.futures import ThreadPoolExecutor
from http import HTTPStatus

import numpy as np

from workers.contract import (
    BATCH_KEY,
    HISTORY_KEY,
    HISTORY_STATE_KEY,
    IMAGE_KEY,
    NUM_SAMPLES_KEY,
    PCD_PROTOCOL,
    PREFIX_KEY,
    PROMPT_KEY,
    RESIZE_KEY,
    SEED_KEY,
    STATE_KEY,
    STEP_KEY,
    is_token_policy,
)
from workers.remote import DEFAULT_MAX_MESSAGE_BYTES, wire
from workers.remote.hosts import allowed_hosts, host_allowed, origin_allowed
from workers.simulators.base import Observation

log = logging.getLogger(__name__)
DEFAULT_MAX_BATCH = 8  # images per request: benchmarks/policy_server_fairness.py (BENCHMARKS.md)
DEFAULT_MAX_SAMPLES = 256  # samples per image per request (PCD asks for 24 a decision)
DEFAULT_WORK_QUANTUM = 64  # sampled actions per scheduled job: a PCD decision (2 images x 24) is one job
SERVER_FAILED = "the server failed on this request (its log has the details)"


class PolicyServer:
    def __init__(self, policy, host: str = "127.0.0.1", port: int = 8000,
                 max_message_bytes: int = DEFAULT_MAX_MESSAGE_BYTES, camera: str | None = None,
                 max_batch: int = DEFAULT_MAX_BATCH, max_samples: int = DEFAULT_MAX_SAMPLES,
                 work_quantum: int | None = DEFAULT_WORK_QUANTUM, allowed_origins: tuple[str, ...] = ()):
        """``work_quantum=None`` runs each request as one job (first come, first served by request: what the
        server did before work quanta; the fairness benchmark's "before")."""
        self.policy, self.host, self.port = policy, host, port
        self.max_samples, self.work_quantum, self.allowed_origins = max_samples, work_quantum, tuple(allowed_origins)
        self.allowed_hosts = allowed_hosts(host)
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
        meta = {"server": "pcd-orchestrator", "pcd_protocol": PCD_PROTOCOL, "family": p.family,
                "camera": self.camera, "max_batch": self.max_batch, "max_samples": self.max_samples,
                "image_shape": None if self.image_shape is None else list(self.image_shape),
                "state_dim": self.state_dim, "resize": "only on request ('pcd/resize': true)",
                "observation_window": int(getattr(p, "observation_window", 1))}
        meta.update(getattr(p, "served_metadata", {}))  # what a family adds of its own (LeRobot: its policy type)
        if is_token_policy(p):
            meta.update(num_dims=int(p.num_dims), num_bins=int(p.num_bins))
        else:
            meta.update(horizon=int(p.cfg.horizon), action_dim=int(p.cfg.action_dim))
        return meta

    # -- one request -------------------------------------------------------------------------------
    def infer(self, request: dict) -> dict:
        """One request's response, its jobs run here one after another (the transport interleaves them)."""
        jobs, assemble = self.plan(request)
        return assemble([job() for job in jobs])

    def plan(self, request: dict):
        """Check a request and cut it into jobs: (jobs, assemble), ``assemble(their results)`` the response.
        Every input error is a ValueError in the project's words, raised here, before any job runs."""
        t0 = time.perf_counter()
        if not isinstance(request, dict):
            raise ValueError(f"an observation must be a map, got {type(request).__name__}")
        obs_batch, batched = self._observations(request)
        instruction = request.get(PROMPT_KEY, "")
        if not isinstance(instruction, str):
            raise ValueError("'prompt' must be a string")

        def done(key: str, value) -> dict:
            return {key: value, "server_timing": {"infer_ms": 1e3 * (time.perf_counter() - t0)}}

        if is_token_policy(self.policy):
            if PREFIX_KEY in request:
                prefix = self._prefix(request[PREFIX_KEY], len(obs_batch))
                return [lambda: self.policy.session(obs_batch, instruction)(prefix)], lambda r: done("logits", r[0])

            def greedy():
                probs = self.policy.action_distribution(obs_batch, instruction)
                return self.policy.tokens_to_action(probs.argmax(-1))[:, None]  # [B, 1, D]: a chunk of 1

            return [greedy], lambda r: done("actions", r[0] if batched else r[0][0])
        try:
            n = int(request.get(NUM_SAMPLES_KEY, 1))
        except (TypeError, ValueError):
            raise ValueError("pcd/num_samples must be an integer") from None
        if not 1 <= n <= self.max_samples:
            raise ValueError(f"pcd/num_samples must be in [1, {self.max_samples}] (metadata max_samples), got {n}")
        self._calls += 1
        seed = int(request.get(SEED_KEY, self._calls))
        per_job = len(obs_batch) if self.work_quantum is None else max(1, self.work_quantum // n)
        parts = [obs_batch[i:i + per_job] for i in range(0, len(obs_batch), per_job)]
        jobs = [lambda part=part: self.policy.sample_actions(part, instruction, n, seed).astype(np.float32)
                for part in parts]

        def assemble(results):
            x = np.concatenate(results)
            return done("actions", x if batched else (x[0, 0] if NUM_SAMPLES_KEY not in request else x[0]))

        return jobs, assemble

    def _prefix(self, value, rows: int) -> np.ndarray:
        """``pcd/prefix``: the tokens chosen so far, int [B, d] with d < num_dims, each one of the bins."""
        prefix = np.asarray(value)
        if prefix.size == 0:
            prefix = prefix.reshape(rows, 0).astype(np.int64) if prefix.ndim <= 2 else prefix
        dims, bins = int(self.policy.num_dims), int(self.policy.num_bins)
        if prefix.dtype.kind not in "iu" or prefix.ndim != 2 or len(prefix) != rows or prefix.shape[1] >= dims \
                or (prefix.size and (prefix.min() < 0 or prefix.max() >= bins)):
            raise ValueError(f"'pcd/prefix' must be integer tokens [{rows}, d] with d < {dims} (num_dims), each in "
                             f"[0, {bins}) (num_bins); got {prefix.dtype} of shape {list(prefix.shape)}")
        return prefix.astype(np.int64)

    def _observations(self, request: dict) -> tuple[list[Observation], bool]:
        image, state = request.get(IMAGE_KEY), request.get(STATE_KEY)
        if not isinstance(image, np.ndarray) or image.dtype != np.uint8:
            raise ValueError("'observation/image' must be a uint8 array [H, W, 3] ([B, H, W, 3] with pcd/batch)")
        batched = bool(request.get(BATCH_KEY, False))
        images = image if batched else image[None]
        if images.ndim != 4 or images.shape[-1] != 3:
            raise ValueError(f"'observation/image' has shape {list(image.shape)}; expected [H, W, 3] or [B, H, W, 3]")
        if len(images) == 0:
            raise ValueError("a batch of 0 images: send at least one")
        if len(images) > self.max_batch:
            raise ValueError(f"a batch of {len(images)} images; this server takes at most {self.max_batch} per "
                             "request (metadata max_batch): split it")
        images = self._sized(images, bool(request.get(RESIZE_KEY, False)))
        if state is None:  # openpi's clients may send no state: zeros of the checkpoint's size
            states = np.zeros((len(images), self.state_dim or 0), np.float32)
        else:
            try:
                states = np.asarray(state, np.float32)
            except (TypeError, ValueError):
                raise ValueError("'observation/state' must be an array of numbers") from None
            states = states if batched else states[None]
        if states.ndim != 2 or len(states) != len(images):
            raise ValueError(f"{len(images)} images but state of shape {list(states.shape)}")
        if self.state_dim is not None and states.shape[1] != self.state_dim:
            raise ValueError(f"state has {states.shape[1]} values; this policy takes {self.state_dim} "
                             "(metadata state_dim)")
        if not np.isfinite(states).all():
            raise ValueError("'observation/state' holds NaN or inf")
        step = int(request.get(STEP_KEY, 0))
        histories = self._histories(request, images, states, batched)
        return [Observation(images={self.camera: np.ascontiguousarray(im)}, proprio=s, step=step, history=h)
                for im, s, h in zip(images, states, histories, strict=True)], batched

    def _histories(self, request: dict, images: np.ndarray, states: np.ndarray, batched: bool) -> list[tuple]:
        """Each row's earlier views (``pcd/history``), checked like the current ones; () for none."""
        if HISTORY_KEY not in request:
            return [()] * len(images)
        past, past_state = request[HISTORY_KEY], request.get(HISTORY_STATE_KEY)
        if not isinstance(past, np.ndarray) or past.dtype != np.uint8:
            raise ValueError("'pcd/history' must be a uint8 array [B, W-1, H, W, 3]")
        past = past if batched else past[None]
        if past.ndim != 5 or len(past) != len(images) or past.shape[-1] != 3:
            raise ValueError(f"'pcd/history' has shape {list(past.shape)}; expected [{len(images)}, W-1, H, W, 3]")
        try:
            past_state = np.asarray(past_state, np.float32)
        except (TypeError, ValueError):
            raise ValueError("'pcd/history_state' must be an array of numbers") from None
        past_state = past_state if batched else past_state[None]
        if past_state.shape != (*past.shape[:2], states.shape[1]) or not np.isfinite(past_state).all():
            raise ValueError(f"'pcd/history_state' must be finite numbers [{len(images)}, {past.shape[1]}, "
                             f"{states.shape[1]}], got shape {list(past_state.shape)}")
        resize = bool(request.get(RESIZE_KEY, False))
        frames = [self._sized(row, resize) if len(row) else row for row in past]
        return [tuple(Observation(images={self.camera: np.ascontiguousarray(im)}, proprio=s, step=0)
                      for im, s in zip(row, row_state, strict=True))
                for row, row_state in zip(frames, past_state, strict=True)]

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
        import cv2  # lazy: OpenCV only where images are resized or drawn

        return np.stack([cv2.resize(im, (w, h), interpolation=cv2.INTER_AREA) for im in images])

    # -- transport ---------------------------------------------------------------------------------
    async def _handler(self, ws) -> None:
        import websockets  # lazy: websockets only where a remote policy or server runs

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
                # checking (and resizing) off the event loop; the policy's jobs one at a time on its thread,
                # so connections with work take turns job by job
                jobs, assemble = await loop.run_in_executor(None, self.plan, wire.unpackb(message))
                results = [await loop.run_in_executor(self._executor, job) for job in jobs]
                await ws.send(wire.packb(assemble(results)))
            except websockets.ConnectionClosed:
                return
            except Exception as err:  # noqa: BLE001 - one line to the client, the traceback to our log
                log.error("request from %s failed:\n%s", ws.remote_address, traceback.format_exc())
                # our input checks speak the project's words; anything else is the server's failure
                line = f"{type(err).__name__}: {err}".splitlines()[0][:500] if isinstance(err, ValueError) \
                    else SERVER_FAILED
                await ws.send(line)
                await ws.close(code=1011, reason="request failed")
                return

    def _health(self, connection, request):
        """/healthz; and the Host and Origin rules (workers/remote/hosts.py) before any websocket opens."""
        if not host_allowed(request.headers.get("Host"), self.allowed_hosts):
            return connection.respond(HTTPStatus.FORBIDDEN, "unknown Host\n")
        if not origin_allowed(request.headers.get("Origin"), self.allowed_origins):
            return connection.respond(HTTPStatus.FORBIDDEN, "this Origin may not connect (pcd serve --allow-origin)\n")
        if request.path == "/healthz":
            return connection.respond(HTTPStatus.OK, "OK\n")
        return None

    async def serve(self, ready: asyncio.Event | None = None, stop: asyncio.Event | None = None) -> None:
        from websockets.asyncio.server import serve  # lazy: websockets only where a remote policy or server runs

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
