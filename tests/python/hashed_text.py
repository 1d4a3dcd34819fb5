"""A stand-in for the frozen MiniLM in tests: hashed word vectors, deterministic and caption-dependent."""
import zlib

import numpy as np

META = {"encoder": "hashed-test", "max_tokens": 64}


def hashed_text(texts):
    """(token_states [B, L, 384], mask [B, L], unit sentence embeddings [B, 384]) as textcache expects."""
    words = [["[cls]", *t.lower().replace(".", "").split(), "[sep]"] for t in texts]
    longest = max(len(w) for w in words)
    states = np.zeros((len(texts), longest, 384), np.float32)
    mask = np.zeros((len(texts), longest), np.int64)
    for b, ws in enumerate(words):
        for i, w in enumerate(ws):
            states[b, i] = np.random.default_rng(zlib.crc32(w.encode())).normal(0, 1, 384)
        mask[b, : len(ws)] = 1
    pooled = (states * mask[..., None]).sum(1) / mask.sum(1, keepdims=True)
    return states, mask, (pooled / np.linalg.norm(pooled, axis=1, keepdims=True)).astype(np.float32)


def hashed_encoder():
    return hashed_text, dict(META)
