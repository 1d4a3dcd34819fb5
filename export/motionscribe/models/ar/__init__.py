from .transformer import ARConfig, ARStep, ARTransformer, make_ar_batch

__all__ = ["ARConfig", "ARStep", "ARTransformer", "make_ar_batch"]
