"""Everything that touches a model, a mask or a simulator, as plain classes usable without Ray."""
