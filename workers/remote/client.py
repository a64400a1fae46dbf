"""Drive a policy served with openpi's websocket + msgpack-numpy protocol.

    policy = RemotePolicy("ws://127.0.0.1:8000")      # reads the server's metadata first
    x = policy.sample_actions([obs, masked], "pick up the red cube", n=24, seed=7)   # [2, 24, H, D]
    agent = PCDSampleAgent(policy)                      # PCD on top, as with a local policy

Against ``pcd serve`` (metadata ``pcd_protocol``) a PCD step is one round trip: both images in one
batched request, n paired, seeded samples each. Against a plain openpi server (a real π0) each
request returns one chunk sampled with the server's own noise, so ``sample_actions`` makes B * n
round trips and ``seed`` cannot pair the original and masked samples (KDE-PM still works: it
compares the two sets' densities, not sample pairs). Token policies are driven through
``pcd/prefix`` requests, one per action dimension.

Every receive has a timeout; a dropped connection is re-opened up to ``max_reconnects`` times with
backoff, and the request re-sent (inference is stateless). An error text from the server is raised
as ``RemotePolicyError`` at once (the same request would fail again).
"""

from __future__ import annotations

import functools
import time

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
    tokens_to_values,
)
from workers.remote import DEFAULT_MAX_MESSAGE_BYTES, is_remote, wire


@functools.cache
def remote_metadata(uri: str) -> dict:
    """The metadata a policy server sends first, asked once per process and address."""
    policy = RemotePolicy(uri, timeout_s=10, max_reconnects=1)
    policy.close()
    return policy.metadata


class RemotePolicyError(RuntimeError):
    """The server could not be reached, or it answered a request with an error."""


class RemotePolicy:
    def __init__(self, uri: str, timeout_s: float = 30.0, max_reconnects: int = 3,
                 max_message_bytes: int = DEFAULT_MAX_MESSAGE_BYTES, camera: str | None = None,
                 image_key: str = IMAGE_KEY, state_key: str = STATE_KEY, resize: bool = False):
        """``resize``: ask the server to resize frames to its policy's input (``pcd/resize``), for a policy whose
        input is not the simulator's frame size (a LeRobot policy trained at its own resolution)."""
        if not is_remote(uri):
            raise ValueError(f"remote policy address {uri!r} must start with ws:// or wss://")
        self.uri, self.timeout_s, self.max_reconnects = uri, timeout_s, max_reconnects
        self.max_message_bytes, self.camera = max_message_bytes, camera
        self.image_key, self.state_key, self.resize = image_key, state_key, resize
        self._ws = None
        self.metadata = self._connect()
        # the view it is sent: the one asked for, else the one the server names, else the task's main view
        self.camera = self.camera or self.metadata.get("camera")
        self.family = str(self.metadata.get("family", "remote"))
        self.extended = int(self.metadata.get("pcd_protocol", 0)) >= PCD_PROTOCOL
        if "num_bins" in self.metadata:
            self.num_dims, self.num_bins = int(self.metadata["num_dims"]), int(self.metadata["num_bins"])
        self.max_batch = int(self.metadata.get("max_batch") or 1 << 30)  # the server's bound on a request
        self.max_samples = int(self.metadata.get("max_samples") or 1 << 30)  # ... and on samples per image
        # observations a decision reads: each request then carries the W - 1 earlier views (pcd/history)
        self.observation_window = int(self.metadata.get("observation_window") or 1)

    # -- transport ---------------------------------------------------------------------------------
    def _connect(self) -> dict:
        # lazy: websockets only where a remote policy or server runs
        from websockets.exceptions import WebSocketException
        from websockets.sync.client import connect

        last = None
        for attempt in range(self.max_reconnects + 1):
            try:
                self._ws = connect(self.uri, open_timeout=self.timeout_s, close_timeout=2, compression=None,
                                   max_size=self.max_message_bytes)
                meta = self._recv()
                if not isinstance(meta, dict):
                    raise RemotePolicyError(f"{self.uri}: the server's first message is not a metadata map")
                return meta
            except (OSError, TimeoutError, WebSocketException) as err:
                last = err
                self.close()
                time.sleep(min(0.2 * 2**attempt, 2.0))
        raise RemotePolicyError(f"cannot reach the policy server at {self.uri} after {self.max_reconnects + 1} "
                                f"attempts: {type(last).__name__}: {last}")

    def _recv(self):
        message = self._ws.recv(timeout=self.timeout_s)
        if isinstance(message, str):  # the server's one-line error; it closes the connection after it
            self.close()
            raise RemotePolicyError(f"the policy server at {self.uri} refused the request: {message}")
        return wire.unpackb(message)

    def infer(self, request: dict) -> dict:
        import websockets  # lazy: websockets only where a remote policy or server runs

        data = wire.packb(request)
        for attempt in range(self.max_reconnects + 1):
            try:
                if self._ws is None:
                    self._connect()
                self._ws.send(data)
                response = self._recv()
                if not isinstance(response, dict):
                    raise RemotePolicyError(f"{self.uri}: a response is not a map")
                return response
            except (websockets.ConnectionClosed, OSError, TimeoutError) as err:
                self.close()
                if attempt == self.max_reconnects:
                    raise RemotePolicyError(f"policy server at {self.uri} dropped the request "
                                            f"{self.max_reconnects + 1} times: {type(err).__name__}: {err}") from err
                time.sleep(min(0.2 * 2**attempt, 2.0))
        raise AssertionError("unreachable")

    def close(self) -> None:
        if self._ws is not None:
            try:
                self._ws.close()
            finally:
                self._ws = None

    # -- requests ----------------------------------------------------------------------------------
    def _request(self, obs_batch, instruction: str, **extra) -> dict:
        request = {self.image_key: np.stack([o.images[self._view(o)] for o in obs_batch]),
                   self.state_key: np.stack([o.proprio for o in obs_batch]).astype(np.float32),
                   PROMPT_KEY: instruction, BATCH_KEY: True, STEP_KEY: int(obs_batch[0].step), **extra}
        if self.resize:
            request[RESIZE_KEY] = True
        if self.observation_window > 1:  # every row's W - 1 earlier views, its first repeated where it has fewer
            past = [o.window(self.observation_window)[:-1] for o in obs_batch]
            request[HISTORY_KEY] = np.stack([np.stack([h.images[self._view(h)] for h in row]) for row in past])
            request[HISTORY_STATE_KEY] = np.stack([np.stack([h.proprio for h in row]) for row in past]
                                                  ).astype(np.float32)
        return request

    def _view(self, obs) -> str:
        """The camera sent: ``camera`` if set, else the observation's main view (its first: base_camera on the
        tabletop tasks, SIMPLER's 3rd_view_camera on Bridge)."""
        view = self.camera or next(iter(obs.images))
        if view not in obs.images:
            raise RemotePolicyError(f"the policy at {self.uri} reads the view {view!r}; the observation has "
                                    f"{', '.join(obs.images)} (serve it with the view it should read)")
        return view

    def _parts(self, obs_batch: list) -> list[list]:
        """The batch in pieces the server takes (its metadata's max_batch)."""
        return [obs_batch[i:i + self.max_batch] for i in range(0, len(obs_batch), self.max_batch)]

    def _single(self, obs, instruction: str) -> dict:
        return {self.image_key: obs.images[self._view(obs)], self.state_key: np.asarray(obs.proprio, np.float32),
                PROMPT_KEY: instruction}

    def sample_actions(self, obs_batch, instruction: str, n: int, seed: int) -> np.ndarray:
        """[B, n, H, D] action chunks."""
        if self.extended:
            if n > self.max_samples:
                raise RemotePolicyError(f"{self.uri} takes at most {self.max_samples} samples per image (metadata "
                                        f"max_samples); asked for {n}")
            extra = {NUM_SAMPLES_KEY: int(n), SEED_KEY: int(seed)}
            return np.concatenate([np.asarray(self.infer(self._request(part, instruction, **extra))["actions"],
                                              dtype=np.float32) for part in self._parts(obs_batch)])
        chunks = [[np.asarray(self.infer(self._single(o, instruction))["actions"], np.float32) for _ in range(n)]
                  for o in obs_batch]
        return np.stack([np.stack(c) for c in chunks])

    def session(self, obs_batch, instruction: str):
        """Token policies: next_logits(prefix [B, d]) -> logits [B, bins], one round trip per call."""
        if not is_token_policy(self):
            raise RemotePolicyError(f"{self.uri} serves a {self.family!r} policy, not a token policy")

        def next_logits(prefix: np.ndarray) -> np.ndarray:
            prefix, start, out = np.asarray(prefix, np.int64), 0, []
            for part in self._parts(obs_batch):
                rows = prefix[start:start + len(part)]
                start += len(part)
                out.append(np.asarray(self.infer(self._request(part, instruction, **{PREFIX_KEY: rows}))["logits"],
                                      dtype=np.float64))
            return np.concatenate(out)

        return next_logits

    def tokens_to_action(self, tokens: np.ndarray) -> np.ndarray:
        return tokens_to_values(tokens, self.num_bins).astype(np.float32)
