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
