"""Statistics shared by the benchmarks."""

from __future__ import annotations

import math

Z95 = 1.959964  # two-sided 95% normal quantile


def wilson_interval(successes: int, n: int) -> tuple[float, float]:
    """95% Wilson score interval of a success rate (sound near 0% and 100%, and for few trials)."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    centre = (p + Z95**2 / (2 * n)) / (1 + Z95**2 / n)
    half = Z95 * math.sqrt(p * (1 - p) / n + Z95**2 / (4 * n * n)) / (1 + Z95**2 / n)
    return (max(centre - half, 0.0), min(centre + half, 1.0))
