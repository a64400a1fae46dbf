"""Remote policies over openpi's policy-server protocol: msgpack-numpy messages over a websocket,
the server's metadata first, then ``infer`` round trips. ``RemotePolicy`` drives any such server (a
real π0 served by openpi, or ``pcd serve`` with an in-house policy); ``PolicyServer`` serves ours."""
