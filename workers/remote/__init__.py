"""Remote policies over openpi's policy-server protocol: msgpack-numpy messages over a websocket,
the server's metadata first, then ``infer`` round trips. ``RemotePolicy`` drives any such server (a
real π0 served by openpi, or ``pcd serve`` with an in-house policy); ``PolicyServer`` serves ours.

This module is the one home of what both sides and the orchestrator share: what a remote address looks
like and how large a message may be."""

SCHEMES = ("ws://", "wss://")
DEFAULT_MAX_MESSAGE_BYTES = 16 << 20  # both ends' cap on one message (websockets' max_size)


def is_remote(checkpoint: str) -> bool:
    """A policy given as ws://host:port (or wss://) is served remotely with openpi's protocol."""
    return checkpoint.startswith(SCHEMES)
