"""The contrast, written once: log p* = (1 + α) log p − α log p_masked.

This is the paper's p* ∝ p · (p / p_masked)^α = p^(1+α) / p_masked^α in log space. Token scores (log-softmax
values, or the reference's raw scores), KDE-PM's fast path, its unfloored check and its unguarded pick all
call it, so a pick and the check of that pick round alike. The one other form is the authors' own arithmetic
in probability space, kept as the ``reference`` preset's (workers.pcd.kde).
"""

from __future__ import annotations


def contrast(logp, logp_masked, alpha: float):
    """(1 + α) · logp − α · logp_masked, elementwise (numpy arrays or floats)."""
    return (1 + alpha) * logp - alpha * logp_masked
