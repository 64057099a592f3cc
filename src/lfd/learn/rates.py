"""Success rates with their uncertainty: the Wilson score interval of ``k`` successes in ``n`` trials."""

from __future__ import annotations

import math


def wilson_interval(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval (``z`` = 1.96: 95 %) of the rate ``k / n``, clipped to [0, 1]; NaNs when n = 0.

    Unlike the normal approximation it stays inside [0, 1] and is not empty at k = 0 or k = n.
    """
    if n == 0:
        return float("nan"), float("nan")
    if not 0 <= k <= n:
        from lfd.errors import InvalidInputError

        raise InvalidInputError(f"k = {k} successes of n = {n} trials: expected 0 <= k <= n")
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


__all__ = ["wilson_interval"]
