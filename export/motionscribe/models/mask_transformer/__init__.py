from .transformer import MaskedConfig, MaskedTransformer, random_masking

__all__ = ["MaskedConfig", "MaskedTransformer", "random_masking"]
