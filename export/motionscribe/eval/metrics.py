"""Text-to-motion metrics over evaluator features (numpy, float64 inside).

Conventions follow the HumanML3D / T2M protocol (Guo et al. 2022): Euclidean distances in the
evaluator's space, R-precision in batches of 32, FID between Gaussian fits of two feature sets.
"""

from __future__ import annotations

import numpy as np


def pairwise_distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Euclidean distance matrix [len(a), len(b)]."""
    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)
    squared = (a * a).sum(1)[:, None] - 2.0 * a @ b.T + (b * b).sum(1)[None, :]
    return np.sqrt(np.maximum(squared, 0.0))


def retrieval_ranks(motion: np.ndarray, text: np.ndarray, batch_size: int = 32) -> np.ndarray:
    """Per pair, the rank (0 = nearest) of its own text among the texts of its batch of batch_size.

    Pairs (motion[i], text[i]) are cut into consecutive batches (a last partial batch gets rank -1: it is
    dropped, as in T2M); within a batch each motion ranks the batch's texts by distance. Ties rank the own
    text last, so identical features cannot score.
    """
    motion = np.asarray(motion, np.float64)
    text = np.asarray(text, np.float64)
    if motion.shape != text.shape:
        raise ValueError(f"motion {motion.shape} and text {text.shape} features must pair up")
    batches = len(motion) // batch_size
    if batches == 0:
        raise ValueError(f"need at least {batch_size} pairs, got {len(motion)}")
    ranks = np.full(len(motion), -1, np.int64)
    for b in range(batches):
        rows = slice(b * batch_size, (b + 1) * batch_size)
        distances = pairwise_distances(motion[rows], text[rows])
        own = np.diag(distances)
        # Rank of the own text = how many other texts are at least as close.
        ranks[rows] = (distances <= own[:, None]).sum(1) - 1
    return ranks


def r_precision(motion: np.ndarray, text: np.ndarray, batch_size: int = 32, top_k: int = 3) -> tuple[np.ndarray, float]:
    """Top-1..top_k retrieval accuracy and MM-Dist over the pairs of full batches (retrieval_ranks): a hit
    at k when the own text is among the k nearest of its batch. Returns (accuracy[k-1] for k = 1..top_k,
    MM-Dist = mean distance of the true pairs)."""
    ranks = retrieval_ranks(motion, text, batch_size)
    used = ranks >= 0
    hits = np.array([(ranks[used] < k).sum() for k in range(1, top_k + 1)], np.float64)
    motion = np.asarray(motion, np.float64)[used]
    text = np.asarray(text, np.float64)[used]
    return hits / used.sum(), float(np.linalg.norm(motion - text, axis=1).mean())


def mm_dist(motion: np.ndarray, text: np.ndarray) -> float:
    """Mean Euclidean distance between each motion feature and its own text feature."""
    return float(np.linalg.norm(np.asarray(motion, np.float64) - np.asarray(text, np.float64), axis=1).mean())


def gaussian_stats(features: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    features = np.asarray(features, np.float64)
    return features.mean(0), np.cov(features, rowvar=False)


def _sqrt_psd(matrix: np.ndarray) -> np.ndarray:
    values, vectors = np.linalg.eigh((matrix + matrix.T) / 2.0)
    return (vectors * np.sqrt(np.clip(values, 0.0, None))) @ vectors.T


def frechet_distance(mu1: np.ndarray, sigma1: np.ndarray, mu2: np.ndarray, sigma2: np.ndarray) -> float:
    """||mu1-mu2||^2 + tr(S1 + S2 - 2 (S1 S2)^1/2).

    tr((S1 S2)^1/2) is computed as tr((A S2 A)^1/2) with A = S1^1/2: the same eigenvalues, but a symmetric
    PSD matrix, so an eigen-decomposition gives it without the complex parts and instabilities
    scipy.linalg.sqrtm shows on near-singular covariances.
    """
    root1 = _sqrt_psd(np.asarray(sigma1, np.float64))
    middle = root1 @ np.asarray(sigma2, np.float64) @ root1
    eig = np.linalg.eigvalsh((middle + middle.T) / 2.0)
    trace_sqrt = np.sqrt(np.clip(eig, 0.0, None)).sum()
    diff = np.asarray(mu1, np.float64) - np.asarray(mu2, np.float64)
    return float(max(diff @ diff + np.trace(sigma1) + np.trace(sigma2) - 2.0 * trace_sqrt, 0.0))


def fid(features_a: np.ndarray, features_b: np.ndarray) -> float:
    return frechet_distance(*gaussian_stats(features_a), *gaussian_stats(features_b))


def diversity(features: np.ndarray, pairs: int, rng: np.random.Generator) -> float:
    """Mean distance between `pairs` random pairs of distinct samples (T2M draws 300 pairs)."""
    features = np.asarray(features, np.float64)
    if len(features) < 2:
        raise ValueError("diversity needs at least two samples")
    first = rng.integers(0, len(features), pairs)
    offset = rng.integers(1, len(features), pairs)  # never pair a sample with itself
    second = (first + offset) % len(features)
    return float(np.linalg.norm(features[first] - features[second], axis=1).mean())


def multimodality(features: np.ndarray, pairs: int, rng: np.random.Generator) -> float:
    """features [texts, generations, D]: mean distance of `pairs` random distinct pairs within each text."""
    features = np.asarray(features, np.float64)
    texts, generations, _ = features.shape
    if generations < 2:
        raise ValueError("multimodality needs at least two generations per text")
    first = rng.integers(0, generations, (texts, pairs))
    second = (first + rng.integers(1, generations, (texts, pairs))) % generations
    rows = np.arange(texts)[:, None]
    return float(np.linalg.norm(features[rows, first] - features[rows, second], axis=-1).mean())


def mean_and_interval(values: list[float] | np.ndarray) -> tuple[float, float]:
    """Mean and 95% confidence half-width 1.96 * std / sqrt(n) (population std, as the T2M scripts)."""
    values = np.asarray(values, np.float64)
    return float(values.mean()), float(1.96 * values.std() / np.sqrt(len(values)))
