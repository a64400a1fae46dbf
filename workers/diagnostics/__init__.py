"""Diagnostics that read a policy rather than run a sweep: the reliance check (what the action follows:
the object, the cue, both) and gradient saliency. Both run without Ray."""
