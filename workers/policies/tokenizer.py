"""A tiny word tokenizer that needs no vocabulary file and no hub: words hash into a fixed range.

crc32 (not Python's salted ``hash``) keeps ids identical across processes and machines.
"""

from __future__ import annotations

import re
import zlib

import numpy as np

PAD = 0


def tokenize(text: str, vocab_size: int = 1024, max_len: int = 16) -> np.ndarray:
    """Lower-cased words -> ids in [1, vocab_size); padded with 0 to ``max_len``."""
    words = re.findall(r"[a-z0-9]+", text.lower())[:max_len]
    ids = [1 + zlib.crc32(w.encode()) % (vocab_size - 1) for w in words]
    return np.array(ids + [PAD] * (max_len - len(ids)), dtype=np.int64)
