"""Which families share a contract, in a module of its own so that a family's module can read it without
importing the family registry (workers/policies/__init__.py) that loads it."""

TOKEN_FAMILIES = ("ar", "control_token")  # the token contract (PCDTokenAgent); the rest sample actions
CONTROL_FAMILIES = ("control_token", "control_sample")  # the synthetic control: a config.json, no weights
