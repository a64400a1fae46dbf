"""Runs in .venv-openpi (numpy<2, the published openpi-client): drives a `pcd serve` server the way an
openpi robot runtime would, and prints what it got as JSON for tests/test_remote.py to check."""

import json
import sys

import numpy as np
from openpi_client import msgpack_numpy
from openpi_client.websocket_client_policy import WebsocketClientPolicy

uri, image_path = sys.argv[1], sys.argv[2]
policy = WebsocketClientPolicy(uri)
image = np.load(image_path)
out = policy.infer({"observation/image": image, "observation/state": np.zeros(5, np.float32),
                    "prompt": "pick up the red cube", "pcd/num_samples": 3, "pcd/seed": 11})
plain = policy.infer({"observation/image": image, "observation/state": np.zeros(5, np.float32),
                      "prompt": "pick up the red cube"})
try:
    msgpack_numpy.packb({"x": np.array([object()], dtype=object)})
    refused = False
except ValueError:
    refused = True
print(json.dumps({"metadata": policy.get_server_metadata(), "actions": np.asarray(out["actions"]).tolist(),
                  "plain_shape": list(np.asarray(plain["actions"]).shape), "numpy": np.__version__,
                  "client_refuses_objects": refused}))
