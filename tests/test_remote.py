"""openpi's policy-server protocol: the wire format, `pcd serve` + RemotePolicy on loopback, and the
published openpi-client (in its own numpy<2 venv) against our server. Policies here are random-weight
checkpoints the tests build: these check the transport and contracts, not task skill."""

import json
import os
import socket
import subprocess
import urllib.request
from pathlib import Path

import msgpack
import numpy as np
import pytest

from tests.test_batching import _checkpoint, _obs
from workers.pcd import TokenContrastConfig
from workers.pcd.token_agent import PCDTokenAgent
from workers.policies import load_policy
from workers.remote import wire
from workers.remote.client import RemotePolicy, RemotePolicyError
from workers.remote.server import PolicyServer, serve_in_thread

ROOT = Path(__file__).resolve().parents[1]
INSTR = "pick up the red cube"


@pytest.fixture(scope="module", params=["diffusion", "flow", "ar"])
def served(request, tmp_path_factory):
    family = request.param
    policy = load_policy(family, _checkpoint(family, tmp_path_factory.mktemp(family)))
    server = PolicyServer(policy, port=0, max_message_bytes=1 << 20)
    stop = serve_in_thread(server)
    yield family, policy, f"ws://127.0.0.1:{server.port}"
    stop()


def test_wire_round_trips_arrays_and_refuses_objects():
    msg = {"a": np.arange(6, dtype=np.float32).reshape(2, 3), "s": np.int64(4), "p": "text", "n": [1, 2]}
    back = wire.unpackb(wire.packb(msg))
    np.testing.assert_array_equal(back["a"], msg["a"])
    assert back["a"].dtype == np.float32 and back["s"] == 4 and back["p"] == "text" and back["n"] == [1, 2]
    with pytest.raises(wire.WireError, match="object"):
        wire.packb({"x": np.array([object()], dtype=object)})
    evil = msgpack.packb({b"__ndarray__": True, b"data": b"\0" * 8, b"dtype": "|O", b"shape": [1]})
    with pytest.raises(wire.WireError, match="dtype object"):
        wire.unpackb(evil)
    short = msgpack.packb({b"__ndarray__": True, b"data": b"\0" * 3, b"dtype": "<f4", b"shape": [2]})
    with pytest.raises(wire.WireError, match="3 bytes"):
        wire.unpackb(short)
    with pytest.raises(wire.WireError, match="undecodable"):
        wire.unpackb(b"\xc1garbage")


def test_remote_policy_equals_the_local_one(served):
    family, policy, uri = served
    remote = RemotePolicy(uri)
    assert remote.metadata["family"] == family and remote.extended
    o, m = _obs(0), _obs(1)
    if family == "ar":
        cfg = TokenContrastConfig(alpha=0.7)
        np.testing.assert_array_equal(PCDTokenAgent(remote).act(o, m, INSTR, cfg)[0],
                                      PCDTokenAgent(policy).act(o, m, INSTR, cfg)[0])
    else:
        np.testing.assert_allclose(remote.sample_actions([o, m], INSTR, 5, 3),
                                   policy.sample_actions([o, m], INSTR, 5, 3), atol=1e-6)
    remote.close()


def test_bad_requests_oversized_messages_and_dead_servers_are_clear_errors(served):
    _, _, uri = served
    remote = RemotePolicy(uri, timeout_s=5, max_reconnects=1)
    with pytest.raises(RemotePolicyError, match="observation/image"):
        remote.infer({"observation/image": np.zeros((4, 4), np.float32), "prompt": INSTR})
    big = {"observation/image": np.zeros((1024, 1024, 3), np.uint8), "prompt": INSTR}  # 3 MB > the 1 MB cap
    with pytest.raises(RemotePolicyError, match="dropped the request 2 times"):
        remote.infer(big)
    assert remote.infer({"observation/image": _obs(0).images["base_camera"],
                         "observation/state": _obs(0).proprio, "prompt": INSTR})["actions"].ndim == 2
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        free = s.getsockname()[1]
    with pytest.raises(RemotePolicyError, match="after 2 attempts"):
        RemotePolicy(f"ws://127.0.0.1:{free}", timeout_s=1, max_reconnects=1)
    with pytest.raises(ValueError, match="ws://"):
        RemotePolicy("http://127.0.0.1:1")
    port = uri.rsplit(":", 1)[1]
    assert urllib.request.urlopen(f"http://127.0.0.1:{port}/healthz", timeout=5).status == 200


def test_the_server_refuses_inputs_it_cannot_serve_in_one_line(served, caplog):
    """#30: wrong-size images (unless resizing was asked for), non-finite or wrong-size state and batches over
    the advertised bound are refused; the client gets one line, the server logs the traceback."""
    _, policy, uri = served
    remote = RemotePolicy(uri, timeout_s=5, max_reconnects=0)
    meta = remote.metadata
    size = policy.cfg.image_size
    assert meta["image_shape"] == [size, size, 3] and meta["state_dim"] == 5 and meta["max_batch"] >= 1
    assert _obs(0).images["base_camera"].shape == (size, size, 3)
    state = _obs(0).proprio
    for shape in ((2 * size, 2 * size, 3), (1, 1, 3), (300, 1, 3), (size + 1, size, 3)):
        with pytest.raises(RemotePolicyError, match=f"this policy takes {size}x{size}") as err:
            remote.infer({"observation/image": np.zeros(shape, np.uint8), "observation/state": state, "prompt": INSTR})
        assert "Traceback" not in str(err.value) and "\n" not in str(err.value)  # one line
    resized = remote.infer({"observation/image": np.zeros((2 * size, 2 * size, 3), np.uint8),
                            "observation/state": state, "prompt": INSTR, "pcd/resize": True})
    assert np.isfinite(resized["actions"]).all()
    for bad, words in ((np.full(5, np.nan, np.float32), "NaN or inf"), (np.full(5, np.inf, np.float32), "NaN or inf"),
                       (np.zeros(7, np.float32), "takes 5")):
        with pytest.raises(RemotePolicyError, match=words):
            remote.infer({"observation/image": _obs(0).images["base_camera"], "observation/state": bad,
                          "prompt": INSTR})
    over = meta["max_batch"] + 1
    with pytest.raises(RemotePolicyError, match=f"a batch of {over} images"):
        remote.infer({"observation/image": np.zeros((over, size, size, 3), np.uint8), "pcd/batch": True,
                      "observation/state": np.zeros((over, 5), np.float32), "prompt": INSTR})
    assert "Traceback" in caplog.text  # ... which the server logged
    remote.close()


def test_a_client_splits_batches_over_the_servers_bound(tmp_path):
    policy = load_policy("diffusion", _checkpoint("diffusion", tmp_path))
    server = PolicyServer(policy, port=0, max_batch=2)
    stop = serve_in_thread(server)
    try:
        remote = RemotePolicy(f"ws://127.0.0.1:{server.port}")
        batch = [_obs(i) for i in range(5)]
        np.testing.assert_allclose(remote.sample_actions(batch, INSTR, 3, 7), policy.sample_actions(batch, INSTR, 3, 7),
                                   atol=1e-6)
        remote.close()
    finally:
        stop()


def test_a_silent_server_times_out():
    with socket.socket() as s:  # accepts TCP, never speaks websocket
        s.bind(("127.0.0.1", 0))
        s.listen()
        with pytest.raises(RemotePolicyError, match="cannot reach"):
            RemotePolicy(f"ws://127.0.0.1:{s.getsockname()[1]}", timeout_s=0.5, max_reconnects=0)


OPENPI_PY = ROOT / ".venv-openpi" / "bin" / "python"


@pytest.mark.skipif(not OPENPI_PY.exists(), reason="scripts/setup.sh creates .venv-openpi (openpi-client, numpy<2)")
def test_published_openpi_client_drives_our_server(tmp_path, tmp_path_factory):
    policy = load_policy("flow", _checkpoint("flow", tmp_path_factory.mktemp("flow_openpi")))
    server = PolicyServer(policy, port=0)
    stop = serve_in_thread(server)
    try:
        o = _obs(5)
        np.save(tmp_path / "image.npy", o.images["base_camera"])
        out = subprocess.run([str(OPENPI_PY), str(ROOT / "tests" / "openpi_client_driver.py"),
                              f"ws://127.0.0.1:{server.port}", str(tmp_path / "image.npy")],
                             capture_output=True, text=True, timeout=120, env={**os.environ, "PYTHONPATH": ""})
    finally:
        stop()
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout)
    assert got["numpy"].startswith("1.") and got["client_refuses_objects"]
    assert got["metadata"]["family"] == "flow" and got["plain_shape"] == [policy.cfg.horizon, 7]
    o.proprio[:] = 0
    np.testing.assert_allclose(np.array(got["actions"]), policy.sample_actions([o], INSTR, 3, 11)[0], atol=1e-5)


class _SlowSamples:
    """A sample policy whose every call takes 50 ms and is logged (who asked, how many images): the order the
    server ran them in is the schedule."""

    family, num_dims = "diffusion", 7

    class cfg:  # noqa: N801 - a config stand-in
        horizon, action_dim, image_size, proprio_dim, cameras = 1, 7, None, None, ("base_camera",)

    def __init__(self):
        self.calls = []

    def sample_actions(self, obs_batch, instruction, n, seed):
        import time

        self.calls.append((instruction, len(obs_batch), n))
        time.sleep(0.05)
        return np.zeros((len(obs_batch), n, 1, 7), np.float32)


def _request(images: int, n: int, prompt: str) -> dict:
    return {"observation/image": np.zeros((images, 8, 8, 3), np.uint8), "observation/state": np.zeros((images, 0)),
            "prompt": prompt, "pcd/batch": True, "pcd/num_samples": n, "pcd/seed": 0}


def test_the_server_bounds_samples_and_schedules_by_work_not_by_request():
    """#44.3: one request for 8 images x 4096 samples held every other client for 10-11 s. Samples per image
    are bounded (metadata max_samples), and a heavy request runs as jobs of at most work_quantum sampled
    actions: a light client that asks while it runs is served after the heavy client's current job."""
    import threading

    policy = _SlowSamples()
    server = PolicyServer(policy, port=0, max_batch=8, max_samples=64, work_quantum=64)
    jobs, _ = server.plan(_request(8, 64, "heavy"))
    assert len(jobs) == 8  # one image of 64 samples a job
    assert len(server.plan(_request(2, 24, "pcd"))[0]) == 1  # a PCD decision is one job
    stop = serve_in_thread(server)
    try:
        heavy = RemotePolicy(f"ws://127.0.0.1:{server.port}")
        assert heavy.metadata["max_samples"] == 64
        with pytest.raises(RemotePolicyError, match="max_samples"):
            heavy.infer(_request(1, 65, "too many"))
        heavy = RemotePolicy(f"ws://127.0.0.1:{server.port}")
        light = RemotePolicy(f"ws://127.0.0.1:{server.port}")
        worker = threading.Thread(target=heavy.infer, args=(_request(8, 64, "heavy"),))
        policy.calls.clear()
        worker.start()
        while not policy.calls:
            pass
        light.infer(_request(1, 1, "light"))
        worker.join()
        order = [who for who, _, _ in policy.calls]
        assert order.count("heavy") == 8 and order.index("light") <= 2, order  # not after all 8 heavy jobs
        heavy.close()
        light.close()
    finally:
        stop()


def test_browser_pages_and_foreign_hosts_are_refused_unless_allowed(tmp_path):
    """#44.3: any web page can open a websocket to ws://127.0.0.1; programs send no Origin."""
    import http.client

    from websockets.exceptions import InvalidStatus
    from websockets.sync.client import connect

    server = PolicyServer(_SlowSamples(), port=0, allowed_origins=("http://localhost:3000",))
    stop = serve_in_thread(server)
    uri = f"ws://127.0.0.1:{server.port}"
    try:
        with pytest.raises(InvalidStatus, match="403"):
            connect(uri, origin="http://evil.example", open_timeout=5)
        connect(uri, origin="http://localhost:3000", open_timeout=5).close()  # listed
        connect(uri, open_timeout=5).close()  # no Origin: a program
        for host, status in (("evil.example", 403), (f"localhost:{server.port}", 200)):
            conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=5)
            conn.request("GET", "/healthz", headers={"Host": host})
            assert conn.getresponse().status == status, host
            conn.close()
    finally:
        stop()


def test_missing_state_bad_prefixes_and_server_failures_get_one_line_in_our_words(tmp_path):
    """#44.3: one unbatched image without observation/state was refused with "1 images but state of shape
    [1, 1, 5]" (zeros were meant); a batch of 0 and a bad pcd/prefix returned a raw IndexError; a failure
    inside the policy sent the exception's own text."""
    ar = load_policy("ar", _checkpoint("ar", tmp_path))
    server = PolicyServer(ar, port=0)
    stop = serve_in_thread(server)
    uri = f"ws://127.0.0.1:{server.port}"
    try:
        o = _obs(0)
        got = RemotePolicy(uri).infer({"observation/image": o.images["base_camera"], "prompt": INSTR})
        o.proprio[:] = 0
        want = ar.tokens_to_action(ar.action_distribution([o], INSTR).argmax(-1))
        np.testing.assert_allclose(got["actions"][0], want[0], atol=1e-6)
        size = ar.cfg.image_size
        cases = [({"observation/image": np.zeros((0, size, size, 3), np.uint8), "pcd/batch": True,
                   "observation/state": np.zeros((0, 5), np.float32)}, "a batch of 0 images"),
                 ({"observation/image": o.images["base_camera"], "pcd/prefix": [[1, 2, 3, 4, 5, 6, 7]]}, "pcd/prefix"),
                 ({"observation/image": o.images["base_camera"], "pcd/prefix": [[99999]]}, "pcd/prefix"),
                 ({"observation/image": o.images["base_camera"], "pcd/prefix": [[0.5]]}, "pcd/prefix")]
        for body, words in cases:
            with pytest.raises(RemotePolicyError, match=words) as err:
                RemotePolicy(uri).infer({**body, "prompt": INSTR})
            assert "IndexError" not in str(err.value) and "\n" not in str(err.value)
    finally:
        stop()

    class Broken(_SlowSamples):
        def sample_actions(self, obs_batch, instruction, n, seed):
            raise IndexError("index 3 is out of bounds for axis 0 with size 2")

    server = PolicyServer(Broken(), port=0)
    stop = serve_in_thread(server)
    try:
        with pytest.raises(RemotePolicyError, match="the server failed on this request") as err:
            RemotePolicy(f"ws://127.0.0.1:{server.port}").infer(_request(1, 2, "x"))
        assert "IndexError" not in str(err.value)
    finally:
        stop()
