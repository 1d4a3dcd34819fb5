"""The contract sampler's model calls (motionscribe.sampling's step_fn / model_fn) over ONNX Runtime sessions
or the torch modules the graphs are exported from, and the caller's side of the key/value cache."""
from __future__ import annotations

import numpy as np


def _guided_text(text_states: np.ndarray, text_mask: np.ndarray, guided: bool):
    text_states = np.asarray(text_states, dtype=np.float32)
    text_mask = np.asarray(text_mask, dtype=np.int64)
    if not guided:
        return text_states, text_mask
    return (np.concatenate([text_states, text_states], 0),
            np.concatenate([text_mask, np.zeros_like(text_mask)], 0))


def write_slot(cache, new, step: int) -> None:
    """The autoregressive step's caller side: writes the step's `new_k` or `new_v` [layers, B, heads, 1,
    head_dim] into cache slot `step`, in place (numpy arrays or torch tensors)."""
    cache[:, :, :, step] = new[:, :, :, 0]


class OrtAutoregressiveStep:
    """step_fn over ONNX Runtime sessions of the autoregressive pair: the text graph runs once here, the
    step graph at every call, holding the KV cache (each step's new key/value written at its slot)."""

    def __init__(self, session, text_session, text_states, text_mask, cache: dict, guided: bool):
        self.session = session
        states, mask = _guided_text(text_states, text_mask, guided)
        self.cross_k, self.cross_v, self.memory_bias = text_session.run(
            None, {"text_states": states, "text_mask": mask})
        rows = states.shape[0]
        shape = (cache["layers"], rows, cache["heads"], cache["length"], cache["head_dim"])
        self.cache_k = np.zeros(shape, np.float32)
        self.cache_v = np.zeros(shape, np.float32)

    def __call__(self, token: int, step: int) -> np.ndarray:
        rows = self.cache_k.shape[1]
        logits, new_k, new_v = self.session.run(None, {
            "token": np.full((rows, 1), token, np.int64),
            "step": np.array([step], np.int64),
            "cross_k": self.cross_k,
            "cross_v": self.cross_v,
            "memory_bias": self.memory_bias,
            "cache_k": self.cache_k,
            "cache_v": self.cache_v,
        })
        write_slot(self.cache_k, new_k, step)
        write_slot(self.cache_v, new_v, step)
        return logits


class OrtMaskedModel:
    """model_fn over an ONNX Runtime session of the masked generator graph."""

    def __init__(self, session, text_states, text_mask, guided: bool):
        self.session = session
        self.text_states, self.text_mask = _guided_text(text_states, text_mask, guided)

    def __call__(self, ids: np.ndarray) -> np.ndarray:
        rows = self.text_states.shape[0]
        tokens = np.repeat(np.asarray(ids, np.int64)[None], rows, 0)
        (logits,) = self.session.run(None, {"tokens": tokens, "text_states": self.text_states,
                                            "text_mask": self.text_mask})
        return logits


class TorchAutoregressiveStep:
    """step_fn over the torch modules the ONNX pair is exported from (`ARTextKV` once, then `ARStep`;
    models/ar/transformer.py), same I/O as the graphs."""

    def __init__(self, ar_step, text_kv, text_states, text_mask, guided: bool):
        import torch

        self.torch = torch
        self.module = ar_step
        states, mask = _guided_text(text_states, text_mask, guided)
        param = next(ar_step.parameters())
        with torch.no_grad():
            self.cross = text_kv(torch.as_tensor(states, device=param.device),
                                 torch.as_tensor(mask, device=param.device))
        self.cache_k, self.cache_v = ar_step.empty_cache(states.shape[0], device=param.device)

    def __call__(self, token: int, step: int) -> np.ndarray:
        torch = self.torch
        rows = self.cache_k.shape[1]
        device = self.cache_k.device
        with torch.no_grad():
            logits, new_k, new_v = self.module(
                torch.full((rows, 1), token, dtype=torch.long, device=device),
                torch.tensor([step], dtype=torch.long, device=device),
                *self.cross, self.cache_k, self.cache_v)
            write_slot(self.cache_k, new_k, step)
            write_slot(self.cache_v, new_v, step)
        return logits.float().cpu().numpy()


class TorchMaskedModel:
    """model_fn over a torch masked generator (models/mask_transformer/transformer.py)."""

    def __init__(self, model, text_states, text_mask, guided: bool):
        import torch

        self.torch = torch
        self.model = model
        states, mask = _guided_text(text_states, text_mask, guided)
        param = next(model.parameters())
        self.text_states = torch.as_tensor(states, device=param.device)
        self.text_mask = torch.as_tensor(mask, device=param.device)

    def __call__(self, ids: np.ndarray) -> np.ndarray:
        torch = self.torch
        rows = self.text_states.shape[0]
        tokens = torch.as_tensor(np.asarray(ids, np.int64), device=self.text_states.device)[None].repeat(rows, 1, 1)
        with torch.no_grad():
            logits = self.model(tokens, self.text_states, self.text_mask)["logits"]
        return logits.float().cpu().numpy()
