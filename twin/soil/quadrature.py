"""Gauss–Legendre quadrature on per-sample intervals, vectorised (used for F_i, F2, F3, F4)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np


@lru_cache(maxsize=64)
def gauss_legendre_01(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and weights of the n-point Gauss–Legendre rule on [0, 1]."""
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


def nodes_on(a: np.ndarray, b: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes x[..., k] and weights w[..., k] of the n-point rule on [a, b], for arrays a, b of equal shape."""
    u, wt = gauss_legendre_01(n)
    span = (b - a)[..., None]
    return a[..., None] + span * u, span * wt
